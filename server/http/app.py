"""The FastAPI application: wiring only. `create_app(settings)` builds it; its lifespan opens the
session store, warms up speech, starts the 3D scene (when enabled) and puts the
`TeachingService` on ``app.state`` for the routes' dependency.

Errors are part of the interface: the exceptions of `sessions`, `speech` and the service become
4xx answers ``{"detail": "<a sentence for the person>"}`` here, in one place.
"""

from __future__ import annotations

import pathlib
from contextlib import asynccontextmanager

from fastapi import Depends, FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException

from parlance.server.auth.errors import Forbidden, NotSignedIn
from parlance.server.auth.identity import IdentityProvider
from parlance.server.http import auth_routes, routes, study_routes
from parlance.server.http.access import DOCUMENTED, authorize
from parlance.server.scene import relay as scene_routes
from parlance.server.teaching.learners import warm_up_learners
from parlance.server.http.boundary import Boundary
from parlance.server.http.limits import BodyLimit, DatabaseBudget
from parlance.server.http.ratelimit import SignInLimiter, TooManyAttempts
from parlance.server.teaching.service import BadRequest, TeachingService
from parlance.server.settings import Settings
from parlance.sessions import ArchiveError, SessionError, SessionStore, StepConflict
from parlance.sessions.errors import (
    AccountError, LinkNotFound, ModelNotFound, NoRecording, NothingToUndo, SessionNotFound,
    StepNotFound, UnknownAccount,
)
from parlance.speech.errors import AudioError

DESCRIPTION = """Teach a robot arm a pick-and-place task with your own words.

Start a session (`POST /api/sessions`); the robot performs an action. Answer it
(`POST /api/sessions/{id}/instructions` with the session's `step`, a recording and/or a button);
the robot learns from the answer, performs its next action and answers with its belief.

**Signing in.** Every route but `/api/config` and `/api/auth/*` needs an account. A browser
signs in with a name and password (`POST /api/auth/sign-in`) or the token of a URL (`POST
/api/auth/link`) and gets a cookie. A script sends `Authorization: Bearer TOKEN`, with a token
from `parlance users token NAME` (on the server's computer) or from `POST /api/auth/token`
(form fields `username`, `password`: the "Authorize" button above does this):

    curl -d username=ada -d password=... http://127.0.0.1:8000/api/auth/token
    curl -H "Authorization: Bearer TOKEN" http://127.0.0.1:8000/api/sessions

On a loopback server the token in the URL `parlance serve` prints works as a Bearer token too.
A teacher sees only their own sessions: another's id answers 404, as a missing one would.
"""


def create_app(settings: Settings | None = None, *, service: TeachingService | None = None) -> FastAPI:
    """The app. ``service`` (tests) replaces the one the lifespan would build."""
    settings = settings or Settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        scene = None
        store = None
        host = None
        if service is None:
            store = SessionStore(settings.data_dir, database=settings.database).open()
            host = _learner_host(settings, store)
            if settings.scene:
                from parlance.server.scene.robots import SceneServer

                scene = SceneServer(port=settings.viser_port)
                app.state.viser_port = scene.start()
            app.state.service = TeachingService(store, scene=scene, host=host)
        else:
            app.state.service = service
        app.state.scene = scene
        app.state.identity = IdentityProvider(app.state.service.store.accounts, settings)
        app.state.identity.start()
        try:
            yield
        finally:
            app.state.identity.stop()
            if scene is not None:
                scene.stop()
            if host is not None:
                host.close()
            if store is not None:
                store.close()

    app = FastAPI(title="Parlance", description=DESCRIPTION, version=routes._version(),
                  lifespan=lifespan)
    app.state.settings = settings
    app.state.viser_port = None
    app.state.sign_in_limiter = SignInLimiter()
    app.add_middleware(DatabaseBudget)
    app.add_middleware(BodyLimit)
    # Outermost: a request the browser boundary refuses reaches nothing else.
    app.add_middleware(Boundary, host=settings.host, allowed_hosts=settings.allowed_hosts)
    _add_error_handlers(app)
    app.include_router(routes.public)
    app.include_router(auth_routes.public)
    app.include_router(auth_routes.signed_in)
    app.include_router(routes.router)
    app.include_router(study_routes.router)
    app.include_router(scene_routes.router, dependencies=[Depends(authorize), *DOCUMENTED])
    # Last: everything the API does not answer is the page.
    app.mount("/", StaticFiles(directory=_webui_dir(), html=True), name="webui")
    return app


def _learner_host(settings: Settings, store: SessionStore):
    """Learners and speech in ``settings.workers`` worker processes, or (0) in this one,
    warmed up (compiled, first calls paid) before the server says it is ready."""
    if settings.workers > 0:
        from parlance.server.teaching.workers import WorkerPool

        return WorkerPool(settings.workers, settings.data_dir, settings.learner_memory_bytes,
                          warm_up=settings.warm_up, database=settings.database)
    from parlance.server.teaching.host import LocalHost
    from parlance.server.teaching.factory import make_learner, reused_from_dict
    from parlance.speech.features import SignalExtractor

    extractor = SignalExtractor.default()
    if settings.warm_up:
        extractor.warm_up()
        warm_up_learners()
    return LocalHost(store, extractor, make_learner, reused_from_dict,
                     settings.learner_memory_bytes)


def _webui_dir() -> str:
    """The installed `webui` package's folder (a real directory: it ships in the wheel)."""
    from parlance import webui

    if getattr(webui, "__file__", None):
        return str(pathlib.Path(webui.__file__).parent)
    return str(next(iter(webui.__path__)))  # pragma: no cover - a namespace package


_STATUS = (
    (NotSignedIn, 401), (Forbidden, 403),
    (SessionNotFound, 404), (StepNotFound, 404), (NoRecording, 404), (ModelNotFound, 404),
    (LinkNotFound, 404), (UnknownAccount, 404),
    (StepConflict, 409),
    (AudioError, 422), (ArchiveError, 422), (BadRequest, 422), (NothingToUndo, 422),
    (AccountError, 422),
    (SessionError, 503),
)


def _add_error_handlers(app: FastAPI) -> None:
    for exc_type, code in _STATUS:
        app.add_exception_handler(exc_type, _handler(code))
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(TooManyAttempts, _too_many_attempts)
    app.add_exception_handler(StarletteHTTPException, _http_error)


def _handler(code: int):
    headers = {"WWW-Authenticate": "Bearer"} if code == 401 else None

    async def handle(request: Request, exc: Exception) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=code, headers=headers)

    return handle


async def _too_many_attempts(request: Request, exc: TooManyAttempts) -> JSONResponse:
    return JSONResponse({"detail": str(exc)}, status_code=429,
                        headers={"Retry-After": str(exc.retry_after)})


async def _validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    """One sentence naming each field at fault, instead of pydantic's list of dicts."""
    parts = []
    for error in exc.errors():
        loc = [str(x) for x in error.get("loc", ()) if x not in ("body", "query", "path", "form")]
        field = ".".join(loc)
        msg = error.get("msg", "is invalid")
        if error.get("type") == "missing":
            parts.append(f"the field '{field}' is missing")
        elif error.get("type") == "json_invalid":
            parts.append("the body is not valid JSON")
        elif field:
            parts.append(f"'{field}': {msg}")
        else:
            parts.append(msg)
    detail = "The request is not valid: " + "; ".join(parts) + "."
    if "/instructions" in request.url.path:
        detail += (" Send a multipart form with 'step' (the session's step) and an 'audio' "
                   "file and/or a 'button'.")
    return JSONResponse({"detail": detail, "errors": _jsonable(exc.errors())}, status_code=422)


async def _http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    detail = exc.detail
    if exc.status_code == 400 and request.method == "POST":
        detail = (f"The request body could not be read as a multipart form ({detail}). Send "
                  "multipart/form-data fields, e.g. 'step', 'audio' and 'button'.")
    return JSONResponse({"detail": detail}, status_code=exc.status_code, headers=exc.headers)


def _jsonable(errors: list[dict]) -> list[dict]:
    return [{"loc": [str(x) for x in e.get("loc", ())], "msg": str(e.get("msg", "")),
             "type": str(e.get("type", ""))} for e in errors]
