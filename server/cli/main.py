"""The `parlance` command. Each package registers its own subcommands; imports stay lazy so
that `parlance --help` is instant and librosa is only loaded by commands that need it."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading

# Small matrices on 2 cores: threaded BLAS fights itself. Set before numpy is imported.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def build_parser() -> argparse.ArgumentParser:
    from parlance.learner import cli as learner_cli
    from parlance.speech import cli as speech_cli
    from parlance.server.cli import multibench
    from parlance.server.cli import serve as server_commands
    from parlance.server.cli import users as user_commands

    parser = argparse.ArgumentParser(
        prog="parlance",
        description="Teach a robot arm a pick-and-place task with your own words.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    bench = sub.add_parser("bench", help="benchmarks that print figures").add_subparsers(
        dest="bench", required=True, metavar="WHAT"
    )
    server_commands.register(sub, bench)
    user_commands.register(sub)
    multibench.register(bench)
    learner_cli.register(sub, bench)
    speech_cli.register(sub, bench)
    return parser


def _exit_on_sigterm(signum, frame) -> None:
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # A terminated bench or experiment unwinds its `finally` blocks, which stop the servers and
    # database clusters it started (the default action would leave them running); `serve`'s
    # uvicorn installs its own handlers once it runs.
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _exit_on_sigterm)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
