"""The browser boundary (ASGI middleware): what a web browser may ask of this server, and what
the answers allow it to do.

A browser sends the teacher's cookie with every request to this server, whoever's page asks,
so two attacks need no password:
- DNS rebinding: a page at ``http://evil.example`` points its name at 127.0.0.1 and reads the
  API as if it were its own origin. Refused by the **Host check**: a request must name this
  server (a loopback name, an IP address, ``--host``, or an ``--allowed-host``).
- Cross-site request forgery: a page posts a form (a "simple" request, sent without asking)
  into the teacher's sessions. Refused by the **Origin check** on every state-changing request
  and every websocket: the Origin (or, without one, the Referer) must be this server, and a
  browser's request without either is refused too (browsers send an Origin on every POST).
  Scripts (curl, httpx) send neither and no cookie: they authenticate by token.
CORS stays closed (no ``Access-Control-Allow-*`` is ever sent; a preflight from another origin
is refused), ``Sec-Fetch-Site`` (when sent) keeps other sites from loading the API even as
``<img>`` or ``<audio>``, and every answer carries the security headers below: the page's CSP
allows its own scripts and styles only (none inline), the scene page's what viser's client needs.
"""

from __future__ import annotations

import ipaddress
import json
import socket
from urllib.parse import urlsplit

from starlette.datastructures import Headers
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from parlance.server.http.limits import drain

STATE_CHANGING = frozenset({"POST", "PUT", "PATCH", "DELETE"})
LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})
WILDCARDS = frozenset({"", "0.0.0.0", "::"})

PAGE_CSP = (
    "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
    "media-src 'self'; connect-src 'self'; frame-src 'self'; worker-src 'self'; "
    "object-src 'none'; base-uri 'none'; form-action 'self'; frame-ancestors 'self'"
)
"""The teaching page (webui/) and every API answer: nothing inline, nothing from elsewhere."""
SCENE_CSP = (
    "default-src 'self'; script-src 'self' 'unsafe-inline' 'unsafe-eval'; "
    "style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; font-src 'self' data:; "
    "connect-src 'self' data: blob:; worker-src 'self' blob:; object-src 'none'; "
    "base-uri 'none'; form-action 'none'; frame-ancestors 'self'"
)
"""viser's client (GET /scene/): one HTML file whose inline script unpacks the app (WebAssembly)
and inserts it as an inline module, with its styles, and whose WebAssembly bindings (Embind)
build functions with ``new Function`` (seen as a violation in Chromium without 'unsafe-eval');
still nothing from another origin. The scene page holds no teacher's data."""
DOCS_CSP = (
    "default-src 'self'; script-src 'self' 'unsafe-inline' https://cdn.jsdelivr.net; "
    "style-src 'self' 'unsafe-inline' https://cdn.jsdelivr.net; "
    "img-src 'self' data: https://fastapi.tiangolo.com https://cdn.redoc.ly; "
    "worker-src 'self' blob:; object-src 'none'; base-uri 'none'; frame-ancestors 'self'"
)
"""FastAPI's /docs and /redoc pages: an inline script and Swagger UI / ReDoc from their CDN."""
SCENE_PAGE = "/scene/"
DOCS_PAGES = ("/docs", "/redoc")

_HEADERS = [
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"same-origin"),
    (b"x-frame-options", b"SAMEORIGIN"),
    (b"cross-origin-resource-policy", b"same-origin"),
    (b"cross-origin-opener-policy", b"same-origin"),
    (b"permissions-policy", b"microphone=(self), camera=(), geolocation=()"),
]


def csp_for(path: str) -> str:
    if path == SCENE_PAGE:
        return SCENE_CSP
    if path.startswith(DOCS_PAGES):
        return DOCS_CSP
    return PAGE_CSP


class HostNames:
    """The names this server answers to. IP addresses always pass: a rebinding page has a
    name of its own, and a browser that asks for an address is on that address's origin."""

    def __init__(self, host: str = "127.0.0.1", allowed: tuple[str, ...] = ()) -> None:
        names = set(LOOPBACK_NAMES)
        if host in WILDCARDS:  # every interface: the names this computer goes by
            names |= _own_names()
        else:
            names.add(host.lower())
        self.any = "*" in allowed
        self.suffixes = tuple(a.lower() for a in allowed if a.startswith("."))
        self.names = frozenset(names | {a.lower().rstrip(".") for a in allowed
                                        if a != "*" and not a.startswith(".")})

    def allows(self, name: str) -> bool:
        name = name.lower().rstrip(".")
        if self.any or name in self.names or name.endswith(".localhost") or _is_ip(name):
            return True
        return any(name.endswith(s) or name == s[1:] for s in self.suffixes)

    def shown(self) -> str:
        return ", ".join(sorted(self.names))


def _own_names() -> set[str]:
    try:
        names = {socket.gethostname(), socket.getfqdn()}
    except OSError:  # pragma: no cover - no resolver at all
        return set()
    names |= {f"{n.split('.')[0]}.local" for n in names if n}
    return {n.lower() for n in names if n}


def _is_ip(name: str) -> bool:
    try:
        ipaddress.ip_address(name.strip("[]"))
    except ValueError:
        return False
    return True


def split_host(value: str) -> tuple[str, int | None]:
    """``example.org:8000`` -> (``example.org``, 8000); ``[::1]:80`` -> (``::1``, 80)."""
    parts = urlsplit("//" + value)
    try:
        port = parts.port
    except ValueError:
        port = -1
    return (parts.hostname or ""), port


def _same_place(origin: str, host_header: str, scheme: str) -> bool:
    """Whether an Origin (or Referer) URL names the server the request was sent to."""
    parts = urlsplit(origin)
    if parts.scheme not in ("http", "https") or not parts.hostname:
        return False
    default = {"http": 80, "https": 443}
    try:
        port = parts.port or default[parts.scheme]
    except ValueError:
        return False
    name, asked_port = split_host(host_header)
    asked_port = asked_port or default.get(scheme, 80)
    return parts.hostname == name.lower() and port == asked_port


def refusal(scope: Scope, names: HostNames) -> str | None:
    """Why the browser boundary refuses this request, or None when it passes."""
    headers = Headers(scope=scope)
    host = headers.get("host", "")
    name, port = split_host(host)
    if not host or port == -1:
        return "The request has no valid Host header; it is refused."
    if not names.allows(name):
        return (f"This server does not answer to the name '{name}' (it serves {names.shown()} "
                "and IP addresses). A web page that gives its own name to this computer's "
                "address (DNS rebinding) is refused. If you reach Parlance under this name on "
                f"purpose, start it with --allowed-host {name}.")
    method = scope.get("method", "GET")
    websocket = scope["type"] == "websocket"
    origin = headers.get("origin")
    site = headers.get("sec-fetch-site")
    scheme = "https" if scope.get("scheme") in ("https", "wss") else "http"
    if method == "OPTIONS" and origin is not None and not _same_place(origin, host, scheme):
        return (f"Cross-origin requests are not allowed (from {origin}): this server's API "
                "answers its own page only.")
    if not (websocket or method in STATE_CHANGING):
        if site in ("cross-site", "same-site") and _is_resource(scope, headers):
            return ("Another site's page may not load this server's data "
                    f"({scope.get('path')}); open Parlance's own page.")
        return None
    what = "websocket" if websocket else f"{method} request"
    if origin is not None:
        if not _same_place(origin, host, scheme):
            return (f"A {what} from another site's page ({origin}) is refused (cross-site "
                    "request forgery): only Parlance's own page may change its sessions.")
        return None
    referer = headers.get("referer")
    if referer is not None and not _same_place(referer, host, scheme):
        return (f"A {what} from another site's page (Referer {urlsplit(referer).netloc}) is "
                "refused (cross-site request forgery).")
    if site in ("cross-site", "same-site"):
        return f"A {what} from another site (Sec-Fetch-Site: {site}) is refused."
    if referer is None and _browser_like(headers):
        return (f"A browser's {what} without an Origin header is refused (browsers send one "
                "with every such request; without it the request may come from another "
                "site). Scripts: send no cookie and authenticate with a token.")
    return None


def _is_resource(scope: Scope, headers: Headers) -> bool:
    """An API or scene answer loaded by a page (fetch, <img>, <audio>), not a navigation."""
    path = scope.get("path", "")
    return (path.startswith(("/api/", "/scene/"))
            and headers.get("sec-fetch-mode") not in ("navigate", None))


def _browser_like(headers: Headers) -> bool:
    """A request a browser sent on its own: it carries its cookies or its fetch metadata."""
    return ("cookie" in headers or "sec-fetch-mode" in headers or "sec-fetch-site" in headers
            or headers.get("user-agent", "").startswith("Mozilla/"))


class Boundary:
    """Refuses what :func:`refusal` refuses (403 and a sentence; a websocket is closed before
    it opens) and adds the security headers to every HTTP answer."""

    def __init__(self, app: ASGIApp, host: str = "127.0.0.1", allowed_hosts: tuple[str, ...] = ()):
        self.app = app
        self.names = HostNames(host, allowed_hosts)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        reason = refusal(scope, self.names)
        if reason is not None:
            if scope["type"] == "websocket":
                return await _refuse_websocket(scope, receive, send, reason)
            if scope["method"] in STATE_CHANGING:
                await drain(receive, 0)
            return await _refuse(send, reason, csp_for(scope["path"]))
        if scope["type"] == "websocket":
            return await self.app(scope, receive, send)
        csp = csp_for(scope["path"]).encode()

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                headers = [(k, v) for k, v in message.get("headers", ())
                           if not k.lower().startswith(b"access-control-")]
                message = {**message, "headers": headers + _HEADERS
                           + [(b"content-security-policy", csp)]}
            await send(message)

        await self.app(scope, receive, with_headers)


async def _refuse(send: Send, reason: str, csp: str) -> None:
    body = json.dumps({"detail": reason}).encode()
    await send({"type": "http.response.start", "status": 403, "headers": [
        (b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()),
        *_HEADERS, (b"content-security-policy", csp.encode())]})
    await send({"type": "http.response.body", "body": body})


async def _refuse_websocket(scope: Scope, receive: Receive, send: Send, reason: str) -> None:
    """A 403 with the reason when the server can say it before accepting, else a close."""
    message = await receive()
    if message["type"] != "websocket.connect":  # pragma: no cover - ASGI guarantees connect
        return
    if "websocket.http.response" in scope.get("extensions", {}):
        body = json.dumps({"detail": reason}).encode()
        await send({"type": "websocket.http.response.start", "status": 403, "headers": [
            (b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]})
        await send({"type": "websocket.http.response.body", "body": body})
        return
    await send({"type": "websocket.close", "code": 1008, "reason": reason[:120]})
