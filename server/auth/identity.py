"""The identity provider: which account a request comes from.

Credentials, in the order they are looked at: an ``Authorization: Bearer TOKEN`` header (a
script's API token, or the URL token of a loopback server), then the ``parlance_session``
cookie a browser got by signing in. Every token is a `secrets.token_urlsafe` value the store
keeps only as a hash (`sessions.accounts`); an unknown, revoked or expired one is no one.

A loopback server (``--host 127.0.0.1``, the default) needs no account to be made first: it
signs in its owner (`Accounts.loopback_owner`) through the token in the URL it prints, as
Jupyter does, which the page trades for the cookie. On any other address, sign-in it is.
"""

from __future__ import annotations

from collections.abc import Mapping

from parlance.server.settings import Settings, is_loopback
from parlance.sessions import Accounts, User
from parlance.sessions.accounts import SIGN_IN_SECONDS

COOKIE = "parlance_session"
URL_TOKEN_SECONDS = SIGN_IN_SECONDS
"""A printed URL works while its server runs (it is revoked at shutdown), and at most this
long should the server be killed instead."""
MAX_TOKEN_LENGTH = 200
"""A token is 43 characters; anything much longer is refused unread (no hashing megabytes)."""


class IdentityProvider:
    """``identify(headers, cookies)`` -> the account, or None (not signed in)."""

    def __init__(self, accounts: Accounts, settings: Settings):
        self.accounts = accounts
        self.settings = settings
        self.loopback = is_loopback(settings.host)
        self.owner: User | None = None
        """The loopback server's owner (None on another address)."""
        self.url_token: str | None = None
        """The token of the URL printed at start (loopback only)."""

    def start(self) -> None:
        """On loopback: the owner's account (made if there is none) and the printed URL's
        token (``settings.url_token`` if given, as `parlance serve` takes $PARLANCE_TOKEN)."""
        if not self.loopback:
            return
        self.owner = self.accounts.loopback_owner()
        self.url_token = self.accounts.issue(self.owner.id, "url", lifetime=URL_TOKEN_SECONDS,
                                             label="printed at start",
                                             token=self.settings.url_token)

    def stop(self) -> None:
        if self.url_token is not None:
            self.accounts.revoke(self.url_token)

    def identify(self, headers: Mapping[str, str], cookies: Mapping[str, str]) -> User | None:
        if not self.settings.auth:  # `serve --auth off` (loopback only): everyone is the owner
            return self.owner
        token = bearer_token(headers.get("authorization")) or cookies.get(COOKIE)
        if not token or len(token) > MAX_TOKEN_LENGTH:
            return None
        return self.accounts.identify(token)

    def token_of(self, headers: Mapping[str, str], cookies: Mapping[str, str]) -> str | None:
        """The credential a request carries (to revoke it at sign-out)."""
        return bearer_token(headers.get("authorization")) or cookies.get(COOKIE)


def bearer_token(header: str | None) -> str | None:
    scheme, _, value = (header or "").partition(" ")
    return value.strip() or None if scheme.lower() == "bearer" else None


def cookie_options(secure: bool) -> dict:
    """The sign-in cookie: unreadable by scripts, not sent on cross-site subrequests, and
    only over HTTPS when the server is served over HTTPS."""
    return {"key": COOKIE, "max_age": SIGN_IN_SECONDS, "httponly": True, "samesite": "lax",
            "secure": secure, "path": "/"}
