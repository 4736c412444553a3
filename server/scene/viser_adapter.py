"""What Parlance needs from viser that its public API does not give, in one place.

1. Which websocket path a client connected on (each page names its session in the path):
   viser 1.x keeps the connection per client in ``ViserServer._websock_server._live_connections``.
2. The client page without viser's developer panel (websocket address, "Save Canvas", "Dev
   Settings"), which covers the scene when it is embedded: viser's own client build with a style
   that hides the floating panel and the phone bottom sheet.
3. A quiet start: viser prints a banner ("viser ... HTTP http://localhost:8080") with
   ``rich.print`` whatever ``verbose`` says, which reads as the app's address; it is not the
   app's address (the scene is reached only through the app's relay), so :func:`start` and
   :func:`stop` silence rich's console while viser starts and stops.

Both rest on viser internals, so the versions are bounded in pyproject.toml (``viser<1.2``) and
:func:`check` fails loudly at start-up when a running server does not have them.
"""

from __future__ import annotations

import contextlib
import pathlib
import threading
from urllib.parse import unquote

import viser

LOOPBACK = "127.0.0.1"
"""viser listens here whatever ``parlance serve --host`` says: only the relay talks to it."""

TESTED = ((1, 0), (1, 2))  # [lowest, highest) major.minor this adapter was checked with

# viser marks its floating panel with data-testid="floating-panel"; on a narrow frame the panel
# becomes a bottom sheet, the Paper directly under the app's root boxes.
HIDE_PANEL_CSS = (
    "<style>[data-testid=floating-panel], #root > div > div > div > .mantine-Paper-root,"
    " .mantine-Notifications-root { display: none !important; }</style>"
)


class ViserIncompatible(RuntimeError):
    """The installed viser lacks an internal the scene relies on."""


def _version() -> tuple[int, int]:
    major, minor = (int(x) for x in viser.__version__.split(".")[:2])
    return major, minor


def check(server: viser.ViserServer) -> None:
    """Raise :class:`ViserIncompatible` unless ``server`` has what this adapter reads."""
    low, high = TESTED
    if not (low <= _version() < high):
        raise ViserIncompatible(
            f"viser {viser.__version__} is not supported (Parlance's scene needs "
            f">={low[0]}.{low[1]},<{high[0]}.{high[1]}): install a supported version."
        )
    live = getattr(getattr(server, "_websock_server", None), "_live_connections", None)
    if not isinstance(live, dict):
        raise ViserIncompatible(
            f"viser {viser.__version__} no longer keeps its websocket connections where "
            "server/scene/viser_adapter.py reads them: the scene cannot tell sessions apart."
        )
    if not client_build().is_file():
        raise ViserIncompatible(f"viser's client page is missing ({client_build()}).")


_quiet_lock = threading.Lock()


@contextlib.contextmanager
def _quiet():
    import rich

    console = rich.get_console()
    with _quiet_lock:
        was, console.quiet = console.quiet, True
        try:
            yield
        finally:
            console.quiet = was


def start(port: int) -> viser.ViserServer:
    """A viser server on loopback (``port``, or the next free one), its banner unprinted."""
    with _quiet():
        return viser.ViserServer(host=LOOPBACK, port=port, verbose=False)


def stop(server: viser.ViserServer) -> None:
    """Stop ``server`` without its "Server stopped" line."""
    with _quiet():
        server.stop()
        thread = getattr(server._websock_server, "_server_thread", None)  # noqa: SLF001 (see module)
        if isinstance(thread, threading.Thread):
            thread.join(timeout=5)


def websocket_path(server: viser.ViserServer, client_id: int) -> str | None:
    """The path (no query, URL-decoded) a client's websocket connected on, or None."""
    try:
        conn = server._websock_server._live_connections[client_id]  # noqa: SLF001 (see module)
        path = conn.request.path
    except (AttributeError, KeyError):
        return None
    return unquote(path.partition("?")[0]).rstrip("/")


def client_build() -> pathlib.Path:
    return pathlib.Path(viser.__file__).parent / "client" / "build" / "index.html"


def client_page() -> str:
    """viser's client page with its developer panel hidden."""
    html = client_build().read_text(encoding="utf-8")
    head_end = html.index("</head>")
    return html[:head_end] + HIDE_PANEL_CSS + html[head_end:]
