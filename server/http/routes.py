"""The HTTP API: each route translates HTTP into one call on the `TeachingService` and back.

Every route of `router` passes through `access.authorize` first: who is asking, and whether
they may act on the session in the path (another teacher's is a 404, as a missing one). Only
`public` (the page's configuration) answers anyone."""

from __future__ import annotations

import importlib.metadata
from typing import Annotated

from fastapi import APIRouter, Depends, File, Form, Request, Response, UploadFile, status

from parlance.learner.frames import FRAMES
from parlance.learner.selection import STRATEGIES
from parlance.learner.world import ACTIONS, COLOURS, default_world
from parlance.server.http.access import DOCUMENTED, Who, authorize
from parlance.server.teaching import schemas
from parlance.server.teaching.service import MODALITIES, Recording, TeachingService, content_type_of
from parlance.server.settings import (
    DEFAULT_ACTION_SELECTION, MAX_IMPORT_BYTES, MAX_UPLOAD_BYTES, is_loopback,
)
from parlance.speech.decode import MAX_SECONDS
from starlette.exceptions import HTTPException

public = APIRouter(prefix="/api")
router = APIRouter(prefix="/api", dependencies=[Depends(authorize), *DOCUMENTED])

_PROBLEMS = {
    400: {"model": schemas.Problem, "description": "A body that is not a readable form."},
    401: {"model": schemas.Problem, "description": "Not signed in."},
    404: {"model": schemas.Problem, "description": "No such session of yours (or step, or "
          "recording): another teacher's session is not found either."},
    409: {"model": schemas.Problem, "description": "The answer is not for the current step."},
    413: {"model": schemas.Problem, "description": "The upload is too large."},
    422: {"model": schemas.Problem, "description": "Input we cannot use; the message says why."},
}


def get_service(request: Request) -> TeachingService:
    return request.app.state.service


Service = Annotated[TeachingService, Depends(get_service)]


def _version() -> str:
    try:
        return importlib.metadata.version("parlance")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - running from a checkout
        return "0+unknown"


@public.get("/config", response_model=schemas.Config, tags=["config"])
def config(request: Request) -> schemas.Config:
    """Limits, the frames' meanings, the action names, where the 3D scene listens and how
    to sign in (anyone may read it: it holds nothing of anyone's)."""
    settings = request.app.state.settings
    return schemas.Config(
        version=_version(),
        frames={name: list(f.meanings) for name, f in FRAMES.items()},
        actions=list(ACTIONS), colours=list(COLOURS), modalities=list(MODALITIES),
        action_selections=list(STRATEGIES), default_action_selection=DEFAULT_ACTION_SELECTION,
        n_states=default_world().n_states,
        limits=schemas.Limits(
            max_upload_bytes=MAX_UPLOAD_BYTES, max_import_bytes=MAX_IMPORT_BYTES,
            max_audio_seconds=MAX_SECONDS, max_name_length=schemas.MAX_NAME_LENGTH,
        ),
        viser_port=request.app.state.viser_port,
        auth={"sign_up": settings.allow_sign_up, "loopback": is_loopback(settings.host),
              "keep_audio": settings.keep_audio},
    )


@router.post("/sessions", response_model=schemas.Session, status_code=status.HTTP_201_CREATED,
             responses=_PROBLEMS, tags=["sessions"])
def create_session(body: schemas.SessionCreate, service: Service, who: Who) -> schemas.Session:
    """Start teaching: the robot performs its first action, which the teacher answers."""
    return service.create(body, owner=who.user.id)


@router.get("/sessions", response_model=list[schemas.SessionSummary], tags=["sessions"])
def list_sessions(service: Service, who: Who) -> list[schemas.SessionSummary]:
    """My sessions (a researcher's study of everyone's: /api/study/sessions)."""
    return service.list(owner=who.user.id)


@router.post("/sessions/import", response_model=schemas.Session,
             status_code=status.HTTP_201_CREATED, responses=_PROBLEMS, tags=["sessions"])
def import_session(archive: Annotated[UploadFile, File(description="A zip from .../export.")],
                   service: Service, who: Who) -> schemas.Session:
    """A new session of mine (with a new id) from an exported archive."""
    return service.import_archive(_read_capped(archive, MAX_IMPORT_BYTES, "session archive"),
                                  owner=who.user.id, keep_audio=who.keep_audio)


@router.get("/sessions/{session_id}", response_model=schemas.Session, responses=_PROBLEMS,
            tags=["sessions"])
def get_session(session_id: str, service: Service) -> schemas.Session:
    return service.get(session_id)


@router.patch("/sessions/{session_id}", response_model=schemas.Session, responses=_PROBLEMS,
              tags=["sessions"])
def rename_session(session_id: str, body: schemas.SessionRename, service: Service) -> schemas.Session:
    return service.rename(session_id, body.name)


@router.delete("/sessions/{session_id}", status_code=status.HTTP_204_NO_CONTENT,
               responses=_PROBLEMS, tags=["sessions"])
def delete_session(session_id: str, service: Service) -> Response:
    service.delete(session_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.post("/sessions/{session_id}/instructions", response_model=schemas.Session,
             responses=_PROBLEMS, tags=["teaching"])
def answer(
    session_id: str,
    service: Service,
    who: Who,
    response: Response,
    step: Annotated[int, Form(ge=0, description="The step answered: the session's `step`.")],
    audio: Annotated[UploadFile | None, File(description="A recording (WAV, FLAC or OGG) "
                                             "of one word, at most 5 MB.")] = None,
    button: Annotated[str | None, Form(description="A button of the frame: correct/wrong "
                                       "(feedback) or left/right/grasp/release (guidance); "
                                       "any of them with auto (a button tells its frame).")] = None,
) -> schemas.Session:
    """The teacher's answer to the robot's last action: a recording, a button, or both. The
    robot learns from it, performs its next action and answers with its new belief."""
    recording = None
    if audio is not None:
        data = _read_capped(audio, MAX_UPLOAD_BYTES, "recording")
        recording = Recording(data, content_type_of(data, audio.content_type))
    button = (button or "").strip() or None
    timings: dict[str, float] = {}
    session = service.answer(session_id, step, recording, button, timings,
                             keep_audio=who.keep_audio)
    # Where the answer's time went (decode+features, learner, SQLite commit, view), for
    # `parlance bench load` and the browser's network panel.
    response.headers["Server-Timing"] = ", ".join(
        f"{name};dur={seconds * 1000:.2f}" for name, seconds in timings.items())
    return session


@router.post("/sessions/{session_id}/undo", response_model=schemas.Session, responses=_PROBLEMS,
             tags=["teaching"])
def undo(session_id: str, body: schemas.Undo, service: Service) -> schemas.Session:
    """Withdraw the latest answer: `step` is the session's current step, and step - 1 (with its
    recording) is deleted; the robot is back before that answer, with the belief it had."""
    return service.undo(session_id, body.step)


@router.post("/sessions/{session_id}/goal", response_model=schemas.Session, responses=_PROBLEMS,
             tags=["teaching"])
def show_goal(session_id: str, service: Service) -> schemas.Session:
    """"Show me": the robot goes to the goal it finds most likely (see `shown`)."""
    return service.show_goal(session_id)


@router.get("/sessions/{session_id}/steps", response_model=list[schemas.Step],
            responses=_PROBLEMS, tags=["teaching"])
def steps(session_id: str, service: Service) -> list[schemas.Step]:
    """Every answered step, with the meaning the most likely hypothesis gives it."""
    return service.steps(session_id)


@router.get("/sessions/{session_id}/steps/{n}/audio", responses={
    200: {"content": {"audio/wav": {}, "audio/flac": {}, "audio/ogg": {}},
          "description": "The recording exactly as uploaded."}, **_PROBLEMS}, tags=["teaching"])
def step_audio(session_id: str, n: int, service: Service) -> Response:
    recording = service.audio(session_id, n)
    return Response(content=recording.data, media_type=recording.content_type)


@router.get("/sessions/{session_id}/export", responses={
    200: {"content": {"application/zip": {}}, "description": "manifest.json + recordings."},
    **_PROBLEMS}, tags=["sessions"])
def export_session(session_id: str, service: Service) -> Response:
    name, data = service.export(session_id)
    return Response(content=data, media_type="application/zip",
                    headers={"Content-Disposition": f'attachment; filename="{name}"'})


def _read_capped(upload: UploadFile, cap: int, what: str) -> bytes:
    """Read an uploaded file, refusing it as soon as it passes ``cap`` bytes."""
    if upload.size is not None and upload.size > cap:
        raise HTTPException(413, f"The {what} is larger than {cap // 2**20} MB; it is refused.")
    data = upload.file.read(cap + 1)
    if len(data) > cap:
        raise HTTPException(413, f"The {what} is larger than {cap // 2**20} MB; it is refused.")
    return data
