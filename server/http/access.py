"""The one check every route passes through (`authorize`): who is asking (the identity
provider) and whether they may act on the session named in the path (the authorizer), asked
once per request as FastAPI dependencies, never inside a handler.

The security schemes are declared here so that /docs shows them (the "Authorize" button takes
an API token; a browser's cookie comes from signing in).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, Security, WebSocketException, status
from fastapi.security import APIKeyCookie, HTTPBearer
from starlette.requests import HTTPConnection

from parlance.server.auth.authorizer import Authorizer, action_of
from parlance.server.auth.errors import Forbidden, NotSignedIn
from parlance.server.auth.identity import COOKIE
from parlance.sessions import SessionNotFound, User

bearer_scheme = HTTPBearer(
    auto_error=False, scheme_name="API token",
    description="`Authorization: Bearer TOKEN`. Get a token with `parlance users token NAME` "
    "on the server's computer, or `POST /api/auth/token` with your name and password; on a "
    "loopback server the token in the URL `parlance serve` prints works too.")
cookie_scheme = APIKeyCookie(
    name=COOKIE, auto_error=False, scheme_name="Sign-in cookie",
    description="Set by `POST /api/auth/sign-in` (name and password) or `POST /api/auth/link` "
    "(the token of a printed URL or of a participant link): HttpOnly, SameSite=Lax, Secure "
    "over HTTPS.")
DOCUMENTED = [Security(bearer_scheme), Security(cookie_scheme)]
"""The schemes as dependencies that only document (they refuse nothing themselves)."""

authorizer = Authorizer()


@dataclass(frozen=True)
class Caller:
    """The account a request comes from, as the routes need it."""

    user: User
    keep_audio: bool
    """Whether this request's recordings are kept (the server's setting and the account's)."""


def caller(conn: HTTPConnection) -> Caller:
    """Who is asking; 401 (a websocket: closed with 1008) when no one is signed in."""
    user = conn.app.state.identity.identify(conn.headers, conn.cookies)
    if user is None:
        _refuse(conn, NotSignedIn())
    return Caller(user, conn.app.state.settings.keep_audio and user.keep_audio)


def authorize(conn: HTTPConnection, who: Annotated[Caller, Depends(caller)]) -> Caller:
    """May ``who`` act on the session in the path (GET reads, DELETE deletes, the rest
    teaches)? Not: the 404 of a missing session, with its message."""
    session_id = conn.path_params.get("session_id")
    if session_id is not None and conn.app.state.settings.auth:
        try:
            authorizer.session(conn.app.state.service.store, who.user,
                               action_of(conn.scope.get("method", "GET")), session_id)
        except SessionNotFound as exc:
            _refuse(conn, exc)
    return who


def researcher(who: Annotated[Caller, Depends(caller)]) -> Caller:
    if not authorizer.may_study(who.user):
        raise Forbidden(f"Studies are for researchers; '{who.user.name}' is a {who.user.role}. "
                        "The owner of the server can make a researcher account with "
                        "`parlance users add NAME --role researcher`.")
    return who


def _refuse(conn: HTTPConnection, exc: Exception):
    if conn.scope["type"] == "websocket":
        raise WebSocketException(code=status.WS_1008_POLICY_VIOLATION, reason=str(exc)[:120])
    raise exc


Who = Annotated[Caller, Depends(caller)]
Researcher = Annotated[Caller, Depends(researcher)]
