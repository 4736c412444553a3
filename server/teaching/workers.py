"""Worker processes for the learners and the speech front-end (`parlance serve --workers N`).

The HTTP process parses requests, holds the sessions' locks and writes the store; the CPU
work of an answer (decoding the recording into a signal, the learner's EM, choosing the next
action) runs in one of N worker processes, so it does not serialise on one interpreter. Each
session is pinned to one worker (the next in turn when the pool first sees it, so that a few
busy sessions spread evenly), where its learner lives; a worker
that has no learner for it, or an outdated one, replays it from the store, which it reads
through its own connection, within what is left of the request's time with the database
(`sessions.budget`: the worker reports what it spent). The store stays the one source of
truth, written only by the HTTP process, one step per transaction, so two answers to one step
still have one winner.

A worker that dies is started again on the next call to it (the call fails with a message;
its sessions are replayed from the store on their next call).
"""

from __future__ import annotations

import importlib
import multiprocessing
import threading

from parlance.server.teaching.host import LocalHost
from parlance.sessions import budget


PRELOAD = ["parlance.server.teaching.workers", "parlance.server.teaching.service", "parlance.server.teaching.learners", "parlance.speech.features", "librosa",
           "sklearn.svm", "parlance.learner.agent"]
"""Imported once by the fork server, before it forks the workers."""


class WorkerDied(RuntimeError):
    """A worker process ended in the middle of a call."""


class _Worker:
    def __init__(self, ctx, index: int, args: tuple):
        self.index, self._ctx, self._args = index, ctx, args
        self.lock = threading.Lock()
        self._start()

    def _start(self) -> None:
        self.conn, child = self._ctx.Pipe()
        self.process = self._ctx.Process(target=_serve, args=(child, *self._args), daemon=True,
                                         name=f"parlance-worker-{self.index}")
        self.process.start()
        child.close()
        self._ready = False

    def call(self, method: str, *args):
        with self.lock:
            try:
                if not self._ready:
                    self._receive()  # the worker says it is ready (after its warm-up)
                    self._ready = True
                spending = budget.current()  # the worker spends the request's budget
                self.conn.send((method, args, None if spending is None else spending.remaining))
                return self._receive(spending)
            except (EOFError, OSError) as exc:
                self._restart()
                raise WorkerDied(f"A worker process ended during '{method}'; it was started "
                                 "again. Try again.") from exc

    def _receive(self, spending: budget.Budget | None = None):
        status, value, spent = self.conn.recv()
        if spending is not None:
            spending.spent += spent
        if status == "error":
            raise _rebuild(*value)
        return value

    def _restart(self) -> None:
        try:
            self.conn.close()
        finally:
            if self.process.is_alive():
                self.process.kill()
            self.process.join(timeout=5)
            self._start()

    def stop(self) -> None:
        with self.lock:
            try:
                self.conn.send(("stop", (), None))
            except OSError:
                pass
            self.process.join(timeout=5)
            if self.process.is_alive():
                self.process.kill()
                self.process.join()
            self.conn.close()


class WorkerPool:
    """``n`` worker processes, each a `LocalHost` on the store in ``data_dir``; the same calls
    as `LocalHost`, each sent to the worker of its session."""

    def __init__(self, n: int, data_dir, memory_bytes: int, warm_up: bool = True,
                 database: str | None = None):
        if n < 1:
            raise ValueError("a worker pool needs at least one worker")
        # The HTTP process has threads: workers are forked from a single-threaded fork server
        # that has imported the heavy modules once (a restart then takes no imports).
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(PRELOAD)
        args = (str(data_dir), max(1, memory_bytes // n), warm_up, database)
        self._workers = [_Worker(ctx, i, args) for i in range(n)]
        self._next = 0
        self._pinned: dict[str, _Worker] = {}
        self._turn = 0
        self._guard = threading.Lock()
        for w in self._workers:
            w.call("stats")  # wait until each is ready

    def __len__(self) -> int:
        return len(self._workers)

    def _of(self, session_id: str) -> _Worker:
        """The session's worker (asked for existing sessions only: the service checks first)."""
        with self._guard:
            worker = self._pinned.get(session_id)
            if worker is None:
                worker = self._pinned[session_id] = self._workers[self._turn]
                self._turn = (self._turn + 1) % len(self._workers)
            return worker

    def worker_of(self, session_id: str) -> int:
        """The index of the worker a session is pinned to."""
        return self._of(session_id).index

    def _idle(self) -> _Worker:
        """A worker not busy now if there is one (for work that belongs to no session)."""
        for w in self._workers:
            if not w.lock.locked():
                return w
        self._next = (self._next + 1) % len(self._workers)
        return self._workers[self._next]

    def signal(self, data: bytes):
        return self._idle().call("signal", data)

    def first_action(self, *args) -> int:
        return self._idle().call("first_action", *args)

    def belief(self, record):
        return self._of(record.id).call("belief", record)

    def answer(self, record, signal, button, rng, answered_at):
        return self._of(record.id).call("answer", record, signal, button, rng, answered_at)

    def show(self, record, rng):
        return self._of(record.id).call("show", record, rng)

    def meanings(self, record):
        return self._of(record.id).call("meanings", record)

    def mistakes(self, record):
        return self._of(record.id).call("mistakes", record)

    def reusable(self, record):
        return self._of(record.id).call("reusable", record)

    def forget(self, session_id: str) -> None:
        self._of(session_id).call("forget", session_id)

    def drop(self, session_id: str) -> None:
        """After the session is deleted: its worker forgets it, and its pin goes."""
        self.forget(session_id)
        with self._guard:
            self._pinned.pop(session_id, None)

    def stats(self) -> list[dict]:
        return [{**w.call("stats"), "pid": w.process.pid} for w in self._workers]

    def pids(self) -> list[int]:
        return [w.process.pid for w in self._workers]

    def close(self) -> None:
        for w in self._workers:
            w.stop()


def _serve(conn, data_dir: str, memory_bytes: int, warm_up: bool, database: str | None) -> None:
    """A worker's loop: one call at a time, answered with ("ok", value) or ("error", ...)."""
    try:
        host = _make_host(data_dir, memory_bytes, warm_up, database)
    except BaseException as exc:
        conn.send(("error", _describe(exc), 0.0))
        return
    conn.send(("ok", None, 0.0))
    while True:
        try:
            method, args, seconds = conn.recv()
        except (EOFError, OSError):
            return
        if method == "stop":
            return
        with budget.budget(budget.BUDGET_S if seconds is None else seconds) as spending:
            try:
                reply = ("ok", getattr(host, method)(*args), spending.spent)
            except BaseException as exc:  # the HTTP process raises it again, as the same type
                reply = ("error", _describe(exc), spending.spent)
        conn.send(reply)


def _make_host(data_dir: str, memory_bytes: int, warm_up: bool, database: str | None) -> LocalHost:
    from parlance.server.teaching.learners import warm_up_learners
    from parlance.server.teaching.factory import make_learner, reused_from_dict
    from parlance.sessions import SessionStore
    from parlance.speech.features import SignalExtractor

    # a worker only reads (its replays), one call at a time: a small pool is enough
    store = SessionStore(data_dir, database=database, pool_size=2).open()
    extractor = SignalExtractor.default()
    if warm_up:
        extractor.warm_up()
        warm_up_learners()
    return LocalHost(store, extractor, make_learner, reused_from_dict, memory_bytes)


def _describe(exc: BaseException) -> tuple[str, str, str]:
    return type(exc).__module__, type(exc).__qualname__, str(exc)


def _rebuild(module: str, name: str, message: str) -> Exception:
    """The worker's exception as the same type, carrying the same message (its constructor's
    own arguments are not needed: the handlers only use the message)."""
    try:
        cls = getattr(importlib.import_module(module), name)
        if isinstance(cls, type) and issubclass(cls, Exception):
            exc = cls.__new__(cls)
            Exception.__init__(exc, message)
            return exc
    except (ImportError, AttributeError):
        pass
    return RuntimeError(f"{name}: {message}")
