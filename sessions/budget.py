"""A request's time with the database: one budget for all its store calls (waiting for a
connection, connecting, the statements), so that a request that touches a database gone away
is refused within the budget however many calls it makes, instead of each call waiting its own
timeout. The HTTP layer opens one budget per request (`server.http.limits.DatabaseBudget`),
a worker process spends the same budget for the request it works for
(`server.teaching.workers`), and the PostgreSQL backend takes every wait from what remains.
SQLite's calls are local and never wait on a network: its backend ignores the budget.

The budget is carried by a context variable: the threads a request runs in (its dependencies,
its endpoint) get a copy of its context, which holds the same `Budget` object.
"""

from __future__ import annotations

import contextvars
from collections.abc import Iterator
from contextlib import contextmanager

BUDGET_S = 4.0
"""A request's time with the database in all: under the 5 s a page may wait for an answer,
and above a restart's few hundred milliseconds of reconnecting."""


class Budget:
    """``seconds`` of database time, ``spent`` so far (by this process, and by the workers
    that reported theirs)."""

    __slots__ = ("seconds", "spent")

    def __init__(self, seconds: float):
        self.seconds = float(seconds)
        self.spent = 0.0

    @property
    def remaining(self) -> float:
        return self.seconds - self.spent


_CURRENT: contextvars.ContextVar[Budget | None] = contextvars.ContextVar(
    "parlance_database_budget", default=None)


@contextmanager
def budget(seconds: float = BUDGET_S) -> Iterator[Budget]:
    """The store calls inside share ``seconds`` of database time."""
    spending = Budget(seconds)
    token = _CURRENT.set(spending)
    try:
        yield spending
    finally:
        _CURRENT.reset(token)


def current() -> Budget | None:
    """The budget of the request being served here (None outside a request: start-up, the
    command line, which give each call `BUDGET_S`)."""
    return _CURRENT.get()
