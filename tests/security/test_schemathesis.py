"""A schemathesis run as each identity (alice, bob, an outsider): requests generated from the
app's OpenAPI schema, valid and invalid, a few per route (seeded, so the run is the same every
time). Whatever they hold: no 5xx, every refusal says why, and nothing bob or the outsider sends
changes alice's sessions or reads her data, even with her session's id in the path."""

from __future__ import annotations

import warnings

import pytest
from hypothesis import HealthCheck, given, settings

from tests.security.conftest import World

schemathesis = pytest.importorskip("schemathesis")

EXAMPLES = 3
"""Per route and identity (~30 routes × 3 identities): the run stays within a minute."""


def _operations(world: World):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        schema = schemathesis.openapi.from_dict(world.app.openapi())
    for result in schema.get_all_operations():
        yield result.ok()


def _request(case, alice_session: str | None):
    path = case.operation.path
    params = dict(case.path_parameters or {})
    if alice_session is not None and "session_id" in params:
        params["session_id"] = alice_session  # aim at alice's session
    for name, value in params.items():
        from urllib.parse import quote

        path = path.replace("{" + name + "}", quote(str(value), safe="") or "%20")
    kwargs: dict = {"params": case.query or None}
    body = case.body
    if body is not None and type(body).__name__ != "NotSet":
        media = case.media_type or ""
        if media == "application/json":
            kwargs["json"] = body
        elif isinstance(body, dict):
            files = {k: (k, v) for k, v in body.items() if isinstance(v, (bytes, bytearray))}
            data = {k: str(v) for k, v in body.items() if k not in files}
            kwargs.update(data=data, files=files or None)
    return case.method.upper(), path, kwargs


def _run(world: World, client, who: str, aim_at_alice: bool):
    before = world.alice.client.get(f"/api/sessions/{world.alice.session['id']}").json()
    failures: list[str] = []
    sent = 0
    for operation in _operations(world):
        @settings(max_examples=EXAMPLES, derandomize=True, database=None, deadline=None,
                  suppress_health_check=list(HealthCheck))
        @given(case=operation.as_strategy())
        def check(case):
            nonlocal sent
            method, path, kwargs = _request(case, world.alice.session["id"] if aim_at_alice else None)
            r = client.request(method, path, **kwargs)
            sent += 1
            if r.status_code >= 500:
                failures.append(f"{who}: {method} {path} -> {r.status_code}")
            elif r.status_code >= 400:
                detail = r.json().get("detail") if r.headers.get("content-type", "").startswith(
                    "application/json") else None
                if not isinstance(detail, str) or len(detail.split()) < 3:
                    failures.append(f"{who}: {method} {path} -> {r.status_code} without a sentence")
            elif aim_at_alice and world.alice.session["id"] in path:
                failures.append(f"{who}: {method} {path} -> {r.status_code} on alice's session")

        check()
    after = world.alice.client.get(f"/api/sessions/{world.alice.session['id']}").json()
    assert sent > 0 and "id" in before
    _run.sent = sent
    return failures, before, after


@pytest.mark.parametrize("who", ["bob", "outsider", "alice"])  # alice last: she may delete
def test_generated_requests_as_each_identity_never_fail_or_reach_another_teacher(world, who):
    client = {"alice": world.alice.client, "bob": world.bob.client, "outsider": world.bare()}[who]
    failures, before, after = _run(world, client, who, aim_at_alice=who != "alice")
    print(f"{who}: {_run.sent} generated requests")
    assert failures == []
    if who != "alice":
        assert after == before
