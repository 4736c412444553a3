"""Routes of the 3D scene: where a page finds its session's robot.

``GET /api/sessions/{id}/scene`` says which port and websocket path show that session (the page
embeds ``http://HOST:PORT/?websocket=ws://HOST:PORT<path>``); ``POST`` on the same address
makes the scene show the session's current state and most likely goal (a page calls it when it
opens a session, e.g. after the server restarted and the scene has not seen it yet).
"""

from __future__ import annotations

from fastapi import APIRouter, Request
from pydantic import BaseModel, Field

from server.scene import scene_path

router = APIRouter(prefix="/api", tags=["scene"])


class SceneInfo(BaseModel):
    port: int | None = Field(description="The viser port (null when the 3D scene is off).")
    path: str = Field(description="The websocket path that shows this session.")
    viewers: int = Field(description="Browser tabs watching this session's robot now.")


def _scene(request: Request):
    return getattr(request.app.state, "scene", None)


@router.get("/sessions/{session_id}/scene", response_model=SceneInfo)
def scene_info(session_id: str, request: Request) -> SceneInfo:
    request.app.state.service.get(session_id)  # 404 for an unknown session
    scene = _scene(request)
    return SceneInfo(
        port=None if scene is None else request.app.state.viser_port,
        path=scene_path(session_id),
        viewers=0 if scene is None else scene.viewers(session_id),
    )


@router.post("/sessions/{session_id}/scene", response_model=SceneInfo)
def scene_sync(session_id: str, request: Request) -> SceneInfo:
    session = request.app.state.service.get(session_id)
    scene = _scene(request)
    if scene is not None:
        scene.sync(session_id, session.state.index, session.belief.top[0].goal.index)
    return scene_info(session_id, request)
