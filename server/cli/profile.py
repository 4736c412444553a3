"""Where an answer's time goes inside the server, without HTTP or a client:
``python -m server.cli.profile [--answers 120] [--profile FILE]``.

One session (feedback frame, words from the shipped speech database) is taught through the
ASGI app called directly, its sync endpoints run inline (so cProfile, with ``--profile``,
sees them). Per block of 20 answers it prints the app's time, the service's (`answer`), the
framework's (the difference: multipart parsing, validation, serialisation, middleware), the
decode and learner parts, the CPU per answer and the response's size. docs/load/README.md
quotes it.
"""

from __future__ import annotations

import argparse
import asyncio
import cProfile
import json
import tempfile
import time

import httpx
import numpy as np


async def _inline(func, *args, **kwargs):
    return func(*args, **kwargs)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--answers", type=int, default=120)
    parser.add_argument("--profile", help="write cProfile statistics to this file")
    args = parser.parse_args(argv)

    import fastapi.dependencies.utils
    import fastapi.routing

    fastapi.routing.run_in_threadpool = _inline
    fastapi.dependencies.utils.run_in_threadpool = _inline
    from parlance.server.http.app import create_app
    from parlance.server.cli.scripted import ScriptedTeacher
    from parlance.server.teaching.service import TeachingService
    from parlance.server.settings import Settings
    from parlance.speech.database import SpeechDatabase, shipped_database_dir

    app = create_app(Settings(data_dir=tempfile.mkdtemp(prefix="parlance-profile-"), workers=0))
    inner: list[tuple[float, dict]] = []
    answer = TeachingService.answer

    def timed(self, session_id, step, recording, button, timings=None, **options):
        parts: dict = {}
        t = time.perf_counter()
        try:
            return answer(self, session_id, step, recording, button, parts, **options)
        finally:
            inner.append((time.perf_counter() - t, parts))
            if timings is not None:
                timings.update(parts)

    TeachingService.answer = timed
    profiler = cProfile.Profile() if args.profile else None

    async def run() -> list[tuple[float, float, int]]:
        async with app.router.lifespan_context(app):
            owner = {"authorization": f"Bearer {app.state.identity.url_token}"}
            status, body = await _call(app, "POST", "/api/sessions", json.dumps({
                "frame": "feedback", "modality": "words", "seed": 1, "secret_goal": 17}).encode(),
                {"content-type": "application/json", **owner})
            session = json.loads(body)
            teacher = ScriptedTeacher(None, "feedback", 17, seed=0,
                                      database=SpeechDatabase(shipped_database_dir()))
            rows = []
            for _ in range(args.answers):
                takes = teacher.takes[teacher.meaning(session)]
                name, content = takes[int(teacher.rng.integers(len(takes)))]
                request = httpx.Request(
                    "POST", f"http://x/api/sessions/{session['id']}/instructions",
                    data={"step": str(session["step"])}, files={"audio": (name, content, "audio/flac")})
                content, headers = request.read(), {**dict(request.headers), **owner}
                wall, cpu = time.perf_counter(), time.process_time()
                if profiler:
                    profiler.enable()
                status, body = await _call(app, "POST", request.url.path, content, headers)
                if profiler:
                    profiler.disable()
                rows.append((time.perf_counter() - wall, time.process_time() - cpu, len(body)))
                if status != 200:
                    raise RuntimeError(body.decode())
                session = json.loads(body)
            return rows

    rows = asyncio.run(run())
    if profiler:
        profiler.dump_stats(args.profile)
    print(f"{args.answers} answers with words through the ASGI app, in process (medians, ms)")
    for lo in range(0, len(rows), 20):
        block = slice(lo, min(lo + 20, len(rows)))
        app_s = np.array([r[0] for r in rows[block]])
        service = np.array([i[0] for i in inner[block]])
        parts = inner[block]
        print(f"  answers {lo}-{block.stop - 1}: app {np.median(app_s) * 1e3:.1f}, framework "
              f"{np.median(app_s - service) * 1e3:.2f}, decode "
              f"{np.median([p['decode'] for _, p in parts]) * 1e3:.1f}, learner "
              f"{np.median([p['learner'] for _, p in parts]) * 1e3:.1f}, commit "
              f"{np.median([p['commit'] for _, p in parts]) * 1e3:.2f}; CPU "
              f"{np.median([r[1] for r in rows[block]]) * 1e3:.1f}; response "
              f"{int(np.median([r[2] for r in rows[block]]))} bytes")
    return 0


async def _call(app, method: str, path: str, body: bytes, headers: dict) -> tuple[int, bytes]:
    """One request straight into the ASGI app: (status, body)."""
    scope = {"type": "http", "method": method, "path": path, "raw_path": path.encode(),
             "query_string": b"", "http_version": "1.1", "scheme": "http", "root_path": "",
             "server": ("127.0.0.1", 80), "client": ("127.0.0.1", 1), "app": app, "state": {},
             "headers": [(k.lower().encode(), v.encode()) for k, v in headers.items()]}
    pending = [{"type": "http.request", "body": body, "more_body": False}]
    out = {"status": 0, "body": b""}

    async def receive():
        if pending:
            return pending.pop()
        await asyncio.Event().wait()  # no disconnect while the app answers

    async def send(message):
        if message["type"] == "http.response.start":
            out["status"] = message["status"]
        elif message["type"] == "http.response.body":
            out["body"] += message.get("body", b"")

    await app(scope, receive, send)
    return out["status"], out["body"]


if __name__ == "__main__":
    raise SystemExit(main())
