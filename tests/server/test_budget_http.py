"""One request, one budget (server/http/limits.py's DatabaseBudget, sessions/budget.py): the
store calls of a request's dependencies and of its endpoint, which run in the server's thread
pool, take their time with the database from the same budget, and no budget outlives its
request."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, FastAPI
from fastapi.testclient import TestClient

from parlance.server.http.limits import DatabaseBudget
from parlance.sessions import budget
from parlance.sessions.budget import BUDGET_S


def identity() -> int:
    """As the sign-in dependency's token lookup would, it spends some of the budget."""
    spending = budget.current()
    spending.spent += 1.5
    return id(spending)


def test_a_request_s_dependencies_and_endpoint_spend_one_budget():
    app = FastAPI()
    app.add_middleware(DatabaseBudget)

    @app.get("/answer")
    def answer(spent_by: Annotated[int, Depends(identity)]):
        spending = budget.current()
        return {"same": id(spending) == spent_by, "remaining": spending.remaining}

    with TestClient(app) as client:
        for _ in range(2):  # a new budget for each request
            assert client.get("/answer").json() == {"same": True, "remaining": BUDGET_S - 1.5}
    assert budget.current() is None
