"""Limits on a request (ASGI middleware): a cap on its body, enforced while it streams in,
and its time with the database (`DatabaseBudget`).

A body whose Content-Length is over the cap is refused without being stored; a body without
one (chunked) is counted as it arrives and refused as soon as it passes the cap. Either way
the rest of the body is first read and thrown away, up to `MAX_DRAIN_BYTES`: a client that
sends its whole body before reading (urllib, httpx, curl) would otherwise see "connection
reset" instead of the 413's message. A body larger still is cut off (the connection closes).
"""

from __future__ import annotations

import json
import re

from starlette.exceptions import HTTPException
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from parlance.sessions.budget import BUDGET_S, budget
from parlance.server.settings import MAX_FORM_OVERHEAD, MAX_IMPORT_BYTES, MAX_JSON_BYTES, MAX_UPLOAD_BYTES

MAX_DRAIN_BYTES = 64 * 2**20
"""The most of a refused body read (and discarded) so that its sender can read the 413."""

_INSTRUCTIONS = re.compile(r"^/api/sessions/[^/]+/instructions/?$")


def limit_for(path: str) -> tuple[int, str]:
    """(cap in bytes, message when over it) for a request path."""
    if _INSTRUCTIONS.match(path):
        return MAX_UPLOAD_BYTES + MAX_FORM_OVERHEAD, (
            f"The recording is larger than {MAX_UPLOAD_BYTES // 2**20} MB; a teaching word "
            "should be a short recording (under 10 seconds)."
        )
    if path.rstrip("/") == "/api/sessions/import":
        return MAX_IMPORT_BYTES, (
            f"The session archive is larger than {MAX_IMPORT_BYTES // 2**20} MB; it is refused."
        )
    return MAX_JSON_BYTES, f"The request body is larger than {MAX_JSON_BYTES // 2**20} MB."


class DatabaseBudget:
    """Every HTTP request's store calls share `sessions.budget.BUDGET_S` of database time: a
    request is refused (503) once it is spent, however many calls it makes."""

    def __init__(self, app: ASGIApp, seconds: float = BUDGET_S):
        self.app, self.seconds = app, seconds

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        with budget(self.seconds):
            await self.app(scope, receive, send)


class BodyLimit:
    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] in ("GET", "HEAD", "OPTIONS"):
            return await self.app(scope, receive, send)
        cap, message = limit_for(scope["path"])
        length = _content_length(scope)
        if length is not None and length > cap:
            if length <= MAX_DRAIN_BYTES:
                await drain(receive, 0)
            return await _too_large(send, message)
        seen = 0

        async def counted() -> Message:
            nonlocal seen
            msg = await receive()
            if msg["type"] == "http.request":
                seen += len(msg.get("body", b""))
                if seen > cap:
                    if msg.get("more_body", False):
                        await drain(receive, seen)
                    # Raised inside body parsing: FastAPI lets HTTPExceptions through as they are.
                    raise HTTPException(status_code=413, detail=message)
            return msg

        await self.app(scope, counted, send)


async def drain(receive: Receive, seen: int) -> None:
    """Read and discard the rest of a request body, at most up to `MAX_DRAIN_BYTES` in all."""
    while seen <= MAX_DRAIN_BYTES:
        msg = await receive()
        if msg["type"] != "http.request":
            return
        seen += len(msg.get("body", b""))
        if not msg.get("more_body", False):
            return


def _content_length(scope: Scope) -> int | None:
    for key, value in scope.get("headers", ()):
        if key == b"content-length":
            try:
                return int(value)
            except ValueError:
                return None
    return None


async def _too_large(send: Send, message: str) -> None:
    body = json.dumps({"detail": message}).encode()
    await send({"type": "http.response.start", "status": 413,
                "headers": [(b"content-type", b"application/json"),
                            (b"content-length", str(len(body)).encode()),
                            (b"connection", b"close")]})
    await send({"type": "http.response.body", "body": body})
