"""Routes of the 3D scene: where a page finds its session's robot, served on the page's origin.

The page embeds viser's client from ``GET /scene/`` (viser's own page, its developer panel
hidden) with ``?websocket=<ws|wss>://<this host>/scene/session/<id>``; that websocket is relayed
to viser's port. So the scene shares the page's scheme (https and wss under ``serve --ssl-*``),
host and origin, and a page never talks to a second port: viser's listens on loopback only and
shows nothing to a client without the relay's key (server/scene/robots.py). The relay's
websocket passes the browser boundary's Host and Origin checks (server/http/boundary.py) like
every request.

``GET /api/sessions/{id}/scene`` says where that is; ``POST`` on the same address makes the scene
show the session's current state and most likely goal (a page calls it when it opens a session,
e.g. after the server restarted); ``POST .../scene/reset-view`` puts the camera back.
"""

from __future__ import annotations

import asyncio
import contextlib
from functools import lru_cache

from fastapi import APIRouter, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import HTMLResponse
from pydantic import BaseModel, Field

from parlance.server.scene import viser_adapter
from parlance.server.scene.robots import scene_path

router = APIRouter(tags=["scene"])

PAGE = "/scene/"
RELAY_PREFIX = "/scene"


class SceneInfo(BaseModel):
    port: int | None = Field(description="The viser port (null when the 3D scene is off).")
    page: str = Field(description="The scene's page on this server (embed it with ?websocket=).")
    path: str = Field(description="The websocket path on this server that shows this session.")
    viewers: int = Field(description="Browser tabs watching this session's robot now.")


class ViewReset(BaseModel):
    viewers: int = Field(description="Browser tabs whose camera went back to the start.")


def _scene(request_or_socket):
    return getattr(request_or_socket.app.state, "scene", None)


@router.get("/api/sessions/{session_id}/scene", response_model=SceneInfo)
def scene_info(session_id: str, request: Request) -> SceneInfo:
    request.app.state.service.get(session_id)  # 404 for an unknown session
    scene = _scene(request)
    return SceneInfo(
        port=None if scene is None else request.app.state.viser_port,
        page=PAGE,
        path=RELAY_PREFIX + scene_path(session_id),
        viewers=0 if scene is None else scene.viewers(session_id),
    )


@router.post("/api/sessions/{session_id}/scene", response_model=SceneInfo)
def scene_sync(session_id: str, request: Request) -> SceneInfo:
    session = request.app.state.service.get(session_id)
    scene = _scene(request)
    if scene is not None:
        scene.sync(session_id, session.state.index, session.belief.top[0].goal.index)
    return scene_info(session_id, request)


@router.post("/api/sessions/{session_id}/scene/reset-view", response_model=ViewReset)
def reset_view(session_id: str, request: Request) -> ViewReset:
    request.app.state.service.get(session_id)
    scene = _scene(request)
    return ViewReset(viewers=0 if scene is None else scene.reset_view(session_id))


@lru_cache(maxsize=1)
def _client_page() -> str:
    return viser_adapter.client_page()


@router.get(PAGE, response_class=HTMLResponse, include_in_schema=False)
def scene_page() -> HTMLResponse:
    return HTMLResponse(_client_page())


@router.websocket(RELAY_PREFIX + "/session/{session_id}")
async def relay(socket: WebSocket, session_id: str) -> None:
    """Relays a page's scene websocket to viser's, both ways, until either side closes."""
    import websockets

    scene = _scene(socket)
    if scene is None:
        await socket.close(code=1013, reason="The 3D scene is off on this server.")
        return
    offered = [p.strip() for p in socket.headers.get("sec-websocket-protocol", "").split(",")]
    protocols = [p for p in offered if p.startswith("viser-v")]
    url = f"ws://{scene.host}:{socket.app.state.viser_port}{scene.upstream_path(session_id)}"
    try:
        upstream = await websockets.connect(url, subprotocols=protocols or None, max_size=None,
                                            compression=None)
    except (OSError, websockets.InvalidHandshake):
        await socket.close(code=1011, reason="The 3D scene does not answer.")
        return
    async with upstream:
        await socket.accept(subprotocol=upstream.subprotocol)

        async def page_to_viser() -> None:
            while True:
                message = await socket.receive()
                if message["type"] == "websocket.disconnect":
                    return
                data = message.get("bytes")
                await upstream.send(data if data is not None else message.get("text", ""))

        async def viser_to_page() -> None:
            async for data in upstream:
                if isinstance(data, bytes):
                    await socket.send_bytes(data)
                else:
                    await socket.send_text(data)

        tasks = [asyncio.create_task(page_to_viser()), asyncio.create_task(viser_to_page())]
        with contextlib.suppress(WebSocketDisconnect, websockets.ConnectionClosed):
            done, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
            for task in pending:
                task.cancel()
            for task in done:
                task.result()
    with contextlib.suppress(RuntimeError, WebSocketDisconnect):
        await socket.close()
