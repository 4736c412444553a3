"""Sign-in attempts are limited per account and per client address (server/http/ratelimit.py),
and the app answers a refused attempt with 429, Retry-After and a sentence."""

from __future__ import annotations

import pytest
from fastapi import Request

from parlance.server.http.ratelimit import SignInLimiter, TooManyAttempts


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def test_an_account_is_locked_after_its_failures_until_the_window_passes():
    clock = Clock()
    limiter = SignInLimiter(failures_per_account=3, window_s=60, clock=clock)
    for i in range(3):
        limiter.check(f"10.0.0.{i}", "Ada")  # from three addresses: still one account
        limiter.failed(f"10.0.0.{i}", "Ada")
    with pytest.raises(TooManyAttempts, match="for this account; try again in 60 seconds") as e:
        limiter.check("10.0.0.9", " ada ")
    assert e.value.retry_after == 60
    limiter.check("10.0.0.9", "grace")  # another account is not locked
    clock.now += 60.5
    limiter.check("10.0.0.9", "ada")


def test_an_address_is_limited_in_failures_and_in_attempts_of_any_outcome():
    clock = Clock()
    limiter = SignInLimiter(failures_per_account=100, failures_per_address=4,
                            attempts_per_address=6, window_s=10, clock=clock)
    for i in range(4):
        limiter.check("10.0.0.1", f"user{i}")  # password spraying: one try per account
        limiter.failed("10.0.0.1", f"user{i}")
    with pytest.raises(TooManyAttempts, match="from this address"):
        limiter.check("10.0.0.1", "user9")
    limiter.check("10.0.0.2", "user9")
    clock.now += 11
    for _ in range(6):
        limiter.check("10.0.0.3", "ada")
        limiter.succeeded("10.0.0.3", "ada")
    with pytest.raises(TooManyAttempts, match="from this address"):
        limiter.check("10.0.0.3", "ada")


def test_a_right_password_clears_the_accounts_failures():
    limiter = SignInLimiter(failures_per_account=2, clock=Clock())
    limiter.failed("a", "ada")
    limiter.succeeded("a", "ada")
    limiter.failed("a", "ada")
    limiter.check("a", "ada")


def test_memory_is_bounded_by_the_number_of_keys_kept():
    limiter = SignInLimiter(failures_per_address=1, clock=Clock(), keys=100)
    for i in range(10_000):
        limiter.failed(f"10.{i // 256}.{i % 256}.1", f"user{i}")
    assert len(limiter._address_failures.events) == 100
    assert len(limiter._account_failures.events) == 100


def test_the_app_answers_a_refused_sign_in_with_429_and_retry_after(tmp_path):
    from fastapi.testclient import TestClient

    from parlance.server.http.app import create_app
    from parlance.server.settings import Settings

    app = create_app(Settings(data_dir=tmp_path, warm_up=False))

    @app.post("/test-sign-in")
    def sign_in(request: Request) -> dict:  # what the sign-in route does first
        request.app.state.sign_in_limiter.check(request.client.host, "ada")
        request.app.state.sign_in_limiter.failed(request.client.host, "ada")
        return {}

    app.router.routes.insert(0, app.router.routes.pop())  # before the page's catch-all mount
    with TestClient(app, base_url="http://127.0.0.1") as client:
        codes = [client.post("/test-sign-in").status_code for _ in range(6)]
        assert codes == [200] * 5 + [429]
        r = client.post("/test-sign-in")
        assert r.status_code == 429 and int(r.headers["retry-after"]) >= 1
        assert "Too many failed sign-ins" in r.json()["detail"]
