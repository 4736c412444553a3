"""`parlance serve`, the product's main command: its options, binding the socket, and running
uvicorn until stopped (the `bench` subcommands register here too, beside `serve`)."""

from __future__ import annotations

import argparse
import os
import pathlib
import socket
import sys

from parlance.server.settings import LEARNER_MEMORY_BYTES, is_loopback
from parlance.sessions.backends import DATABASE_ENV, is_postgres


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


DEFAULT_WORKERS = min(_cores(), 4) if _cores() > 1 else 0
"""One worker process per core (at most 4: each holds ~230 MB), none on a single core: on
this 2-core machine 2 workers answered 84 answers/s at saturation against 56 in the server
process, with a lower p95 too (docs/load/README.md)."""


def register(sub, bench) -> None:
    from parlance.server.cli import bench as bench_commands  # it imports this module's process helpers

    serve = sub.add_parser(
        "serve", help="start the teaching server (web page, API and 3D scene)",
        description="Start Parlance: the teaching page and its API at http://HOST:PORT/ "
        "(API documentation at /docs) and the 3D scene.",
    )
    serve.add_argument("--host", default="127.0.0.1",
                       help="address to listen on (default: 127.0.0.1, this computer only)")
    serve.add_argument("--port", type=int, default=8000, help="HTTP port (default: 8000)")
    serve.add_argument("--allowed-host", action="append", default=[], metavar="NAME",
                       help="another name the server answers to (repeatable; .example.org "
                       "also allows its subdomains): requests that name the server otherwise "
                       "than loopback names, IP addresses or --host are refused (DNS rebinding)")
    serve.add_argument("--data-dir", type=pathlib.Path, default=pathlib.Path("parlance-data"),
                       help="where sessions are stored (default: ./parlance-data)")
    serve.add_argument("--database", metavar="URL", default=os.environ.get(DATABASE_ENV) or None,
                       help="store the sessions in this PostgreSQL database "
                       "(postgresql://USER[:PASSWORD]@HOST[:PORT]/DATABASE), which several "
                       f"servers can share (default: ${DATABASE_ENV} if set, else SQLite in "
                       "--data-dir)")
    serve.add_argument("--ssl-keyfile", type=pathlib.Path, help="TLS key (serve over HTTPS)")
    serve.add_argument("--ssl-certfile", type=pathlib.Path, help="TLS certificate (with --ssl-keyfile)")
    serve.add_argument("--viser-port", type=int, default=8080,
                       help="loopback port of the 3D scene, reached only through this server "
                       "(default: 8080; the next free one if busy)")
    serve.add_argument("--no-scene", action="store_true", help="do not start the 3D scene")
    serve.add_argument("--workers", type=int, default=DEFAULT_WORKERS,
                       help="worker processes for the learners and speech (default: "
                       f"{DEFAULT_WORKERS}; 0 runs them in the server process)")
    serve.add_argument("--http", choices=("auto", "httptools", "h11"), default="auto",
                       help="uvicorn's HTTP parser (default: auto, httptools when installed)")
    serve.add_argument("--loop", choices=("auto", "uvloop", "asyncio"), default="auto",
                       help="uvicorn's event loop (default: auto, uvloop when installed)")
    serve.add_argument("--learner-memory-mb", type=int, default=LEARNER_MEMORY_BYTES // 2**20,
                       help="memory for the learners kept between answers (default: "
                       f"{LEARNER_MEMORY_BYTES // 2**20})")
    serve.add_argument("--allow-sign-up", action="store_true",
                       help="let visitors make their own teacher accounts (default: only "
                       "`parlance users add` makes accounts)")
    serve.add_argument("--keep-audio", choices=("yes", "no"), default="yes",
                       help="keep the recordings (default: yes); no: keep only their 20-dim "
                       "signals, so learning and reuse work but nothing can be played back")
    serve.add_argument("--auth", choices=("on", "off"), default="on",
                       help="off: every request is the owner's, for `bench load --auth off` "
                       "(loopback only; never on a network)")
    serve.set_defaults(func=serve_command)

    b = bench.add_parser(
        "server", help="time answers through the HTTP API",
        description="Start a server on a free port, teach it through the API with recordings "
        "from the shipped speech database and print the median and p95 time from instruction "
        "POST to response, and the start-up time until /api/config answers.",
    )
    b.add_argument("--steps", type=int, default=300, help="answers to time (default: 300)")
    b.add_argument("--json", type=pathlib.Path, help="also write the figures to this JSON file")
    b.set_defaults(func=bench_commands.bench_command)

    load = bench.add_parser(
        "load", help="many teachers at once against a real `parlance serve`",
        description="Start `parlance serve` on a free loopback port and let N simulated "
        "teachers teach it at once (words from the shipped speech database, a think time "
        "between answers); print latency percentiles, errors, offered and achieved rates and "
        "where a step's time goes, then a saturation run (clients answering without pause). "
        "Each run is repeated and the median of each figure is printed.",
    )
    load.add_argument("--teachers", type=int, default=40, help="teachers at once (default: 40)")
    load.add_argument("--think", type=float, default=2.0,
                      help="mean seconds between a response and the next answer (default: 2)")
    load.add_argument("--seconds", type=float, default=20.0, help="length of a run (default: 20)")
    load.add_argument("--saturation-clients", type=int, default=8,
                      help="clients answering without pause in the saturation run (default: 8)")
    load.add_argument("--saturation-seconds", type=float, default=10.0,
                      help="length of a saturation run (default: 10)")
    load.add_argument("--repeat", type=int, default=3, help="runs of each kind (default: 3)")
    load.add_argument("--stored", type=int, default=0,
                      help="first fill the server with this many taught sessions, then "
                      "repeat the load run and compare (e.g. 200)")
    load.add_argument("--stored-steps", type=int, default=10,
                      help="answers in each stored session (default: 10)")
    load.add_argument("--workers", type=int, default=DEFAULT_WORKERS,
                      help="the server's --workers (default: its default)")
    load.add_argument("--serve-args", default="",
                      help="more options for the server, e.g. \"--http h11 --loop asyncio\"")
    load.add_argument("--startup", action="store_true",
                      help="also time two start-ups: the first with an empty numba cache (as "
                      "after an install), then a later one")
    load.add_argument("--auth", choices=("on", "off", "compare"), default="on",
                      help="on (default): each teacher signs in with an account of their own; "
                      "off: a `serve --auth off` server; compare: both servers, loaded in turn, "
                      "and the p95 of on over off, with sign-in times")
    load.add_argument("--json", type=pathlib.Path, help="also write the figures to this JSON file")
    load.set_defaults(func=bench_commands.load_command)


def serve_command(args: argparse.Namespace) -> int:
    if (args.ssl_keyfile is None) != (args.ssl_certfile is None):
        print("parlance serve: give both --ssl-keyfile and --ssl-certfile, or neither.",
              file=sys.stderr)
        return 2
    for path in (args.ssl_keyfile, args.ssl_certfile):
        if path is not None and not path.is_file():
            print(f"parlance serve: there is no file {path}.", file=sys.stderr)
            return 2
    https = args.ssl_keyfile is not None
    if args.auth == "off" and not is_loopback(args.host):
        print("parlance serve: --auth off is for benchmarks on this computer only; it cannot "
              f"be used with --host {args.host}.", file=sys.stderr)
        return 2
    if not is_loopback(args.host):
        print(f"Listening on {args.host}: everyone who can reach this computer must sign in "
              "with an account (`parlance users add NAME` makes one"
              + (", and visitors may sign up" if args.allow_sign_up else "") + ").",
              file=sys.stderr)
        if not https:
            print("Browsers give the microphone to a page only over HTTPS (or on localhost): "
                  "from another computer, words will not record. Start with --ssl-keyfile and "
                  "--ssl-certfile to serve over HTTPS.", file=sys.stderr)

    from parlance.server.http.app import create_app
    from parlance.server.settings import Settings
    from parlance.sessions import SessionError, SessionStore

    database = getattr(args, "database", None)
    if database and not is_postgres(database):
        print(f"parlance serve: --database takes a PostgreSQL URL (postgresql://USER@HOST/"
              f"DATABASE), not '{database}'; without it the sessions are stored in SQLite in "
              "--data-dir.", file=sys.stderr)
        return 2
    try:
        sock = listen(args.host, args.port)
    except OSError as exc:
        print(f"parlance serve: {bind_problem(args.host, args.port, exc)}", file=sys.stderr)
        return 1
    try:  # a damaged or unwritable data dir: say so before anything starts
        SessionStore(args.data_dir, database=database).open().close()
    except SessionError as exc:
        sock.close()
        print(f"parlance serve: {exc}", file=sys.stderr)
        return 1
    if args.workers < 0 or args.learner_memory_mb < 1:
        sock.close()
        print("parlance serve: --workers must be 0 or more and --learner-memory-mb at least 1.",
              file=sys.stderr)
        return 2
    settings = Settings(data_dir=args.data_dir, database=database, host=args.host,
                        allowed_hosts=tuple(args.allowed_host), scene=not args.no_scene,
                        viser_port=args.viser_port, workers=args.workers,
                        learner_memory_bytes=args.learner_memory_mb * 2**20,
                        auth=args.auth == "on", allow_sign_up=args.allow_sign_up,
                        keep_audio=args.keep_audio == "yes",
                        url_token=os.environ.get("PARLANCE_TOKEN") or None)
    shown = {"0.0.0.0": "localhost", "::": "localhost", "::1": "[::1]"}.get(args.host, args.host)
    scheme = "https" if https else "http"
    if database:
        from parlance.sessions.backends.postgres import redacted

        where = redacted(database)
    else:
        where = str(args.data_dir.resolve())
    app = create_app(settings)

    def ready() -> str:
        identity = getattr(app.state, "identity", None)  # set once the app has started
        token = identity and identity.url_token
        url = f"{scheme}://{shown}:{args.port}/" + (f"?token={token}" if token else "")
        return f"Parlance: open {url} (API documentation at /docs); sessions are stored in {where}"

    return run_until_stopped(app, sock, ready, args)


def listen(host: str, port: int) -> socket.socket:
    """The server's listening socket, bound now so that a busy port is reported before any
    start-up work (and no other process can take the port meanwhile)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
        sock.listen(2048)
    except OSError:
        sock.close()
        raise
    sock.set_inheritable(True)
    return sock


def bind_problem(host: str, port: int, exc: OSError) -> str:
    import errno

    if exc.errno == errno.EADDRINUSE:
        return (f"port {port} on {host} is already in use (another Parlance, or another "
                f"program). Stop it, or start on another port: parlance serve --port {port + 1}")
    if exc.errno == errno.EACCES:
        return (f"this user may not listen on port {port} (ports below 1024 need privileges); "
                f"use e.g. --port 8000.")
    if exc.errno == errno.EADDRNOTAVAIL or isinstance(exc, socket.gaierror):
        return f"{host} is not an address of this computer; use e.g. --host 127.0.0.1."
    return f"cannot listen on {host}:{port}: {exc.strerror or exc}."


def run_until_stopped(app, sock: socket.socket, ready, args: argparse.Namespace) -> int:
    """Run uvicorn on ``sock``; print ``ready()`` only once start-up (store, speech and learner
    warm-up, the scene, the printed URL's token) is done and the socket accepts requests."""
    import uvicorn

    https = args.ssl_keyfile is not None
    config = uvicorn.Config(app, log_level="warning", http=getattr(args, "http", "auto"),
                            loop=getattr(args, "loop", "auto"),
                            ssl_keyfile=str(args.ssl_keyfile) if https else None,
                            ssl_certfile=str(args.ssl_certfile) if https else None)

    class Server(uvicorn.Server):
        async def startup(self, sockets=None):
            await super().startup(sockets)
            if self.started:
                print(ready() if callable(ready) else ready, flush=True)

    server = Server(config)
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()
    return 0 if server.started else 1
