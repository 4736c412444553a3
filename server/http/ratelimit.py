"""Sign-in attempts, limited: guessing a password takes as many tries as it takes, so each
client address and each account gets only a few failures a window (and each address a few
attempts, since every attempt costs the server a password hash).

The sign-in route asks :meth:`SignInLimiter.check` before it verifies a password, then tells
:meth:`~SignInLimiter.failed` or :meth:`~SignInLimiter.succeeded`; a refused attempt raises
:class:`TooManyAttempts`, which the app answers with 429, ``Retry-After`` and a sentence.
Counts live in memory (one server process; a restart forgets them).
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict, deque
from typing import Callable


class TooManyAttempts(Exception):
    """Too many sign-in attempts; ``retry_after`` seconds until the next one is heard."""

    def __init__(self, message: str, retry_after: float) -> None:
        super().__init__(message)
        self.retry_after = max(1, math.ceil(retry_after))


class _Window:
    """Timestamps of events per key over the last ``seconds``, for at most ``keys`` keys
    (the least recently seen dropped first: a flood of addresses cannot fill the memory)."""

    def __init__(self, limit: int, seconds: float, keys: int) -> None:
        self.limit, self.seconds, self.keys = limit, seconds, keys
        self.events: OrderedDict[str, deque[float]] = OrderedDict()

    def wait(self, key: str, now: float) -> float:
        """Seconds until ``key`` may have one more event (0: now)."""
        times = self.events.get(key)
        if times is None:
            return 0.0
        while times and times[0] <= now - self.seconds:
            times.popleft()
        if len(times) < self.limit:
            return 0.0
        return times[0] + self.seconds - now

    def add(self, key: str, now: float) -> None:
        times = self.events.setdefault(key, deque())
        self.events.move_to_end(key)
        times.append(now)
        while len(times) > self.limit:
            times.popleft()
        while len(self.events) > self.keys:
            self.events.popitem(last=False)

    def clear(self, key: str) -> None:
        self.events.pop(key, None)


class SignInLimiter:
    """At most ``failures_per_account`` failed sign-ins per account and
    ``failures_per_address`` per client address in ``window_s`` seconds, and at most
    ``attempts_per_address`` attempts of any outcome per address in that window."""

    def __init__(self, failures_per_account: int = 5, failures_per_address: int = 20,
                 attempts_per_address: int = 60, window_s: float = 60.0,
                 clock: Callable[[], float] = time.monotonic, keys: int = 10_000) -> None:
        self.clock = clock
        self._account_failures = _Window(failures_per_account, window_s, keys)
        self._address_failures = _Window(failures_per_address, window_s, keys)
        self._address_attempts = _Window(attempts_per_address, window_s, keys)
        self._lock = threading.Lock()

    def check(self, address: str, account: str) -> None:
        """Raise :class:`TooManyAttempts` if this attempt may not be heard now; else count it."""
        account = account.strip().lower()
        with self._lock:
            now = self.clock()
            wait = self._account_failures.wait(account, now)
            if wait > 0:
                raise TooManyAttempts(
                    f"Too many failed sign-ins for this account; try again in "
                    f"{math.ceil(wait)} seconds.", wait)
            wait = max(self._address_failures.wait(address, now),
                       self._address_attempts.wait(address, now))
            if wait > 0:
                raise TooManyAttempts(
                    f"Too many sign-in attempts from this address; try again in "
                    f"{math.ceil(wait)} seconds.", wait)
            self._address_attempts.add(address, now)

    def failed(self, address: str, account: str) -> None:
        with self._lock:
            now = self.clock()
            self._account_failures.add(account.strip().lower(), now)
            self._address_failures.add(address, now)

    def succeeded(self, address: str, account: str) -> None:
        """A right password clears the account's failures (not the address's)."""
        with self._lock:
            self._account_failures.clear(account.strip().lower())
