"""Signing in and out, one's own account, and deleting all of one's data.

A browser signs in with a name and password (`/api/auth/sign-in`) or with the token of a URL
(`/api/auth/link`: the one a loopback `parlance serve` prints, or a participant link) and gets
the sign-in cookie; a script gets an API token (`/api/auth/token`, OAuth2's password form, so
/docs' "Authorize" can use it too) and sends ``Authorization: Bearer TOKEN``.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Request, Response, status
from fastapi.security import OAuth2PasswordRequestForm

from parlance.server.auth import schemas
from parlance.server.auth.errors import Forbidden, WrongCredentials
from parlance.server.auth.identity import cookie_options
from parlance.server.http.access import DOCUMENTED, Who
from parlance.sessions import User
from parlance.sessions.accounts import API_TOKEN_SECONDS, SIGN_IN_SECONDS

public = APIRouter(prefix="/api/auth", tags=["sign-in"])
signed_in = APIRouter(prefix="/api", tags=["sign-in"], dependencies=DOCUMENTED)

def _accounts(request: Request):
    return request.app.state.service.store.accounts


def _limited(request: Request, account: str, check):
    """``check()`` -> the account or None, under the sign-in rate limiter when the app has
    one (`server.http.ratelimit`): refused early when too many attempts failed."""
    limiter = getattr(request.app.state, "sign_in_limiter", None)
    address = request.client.host if request.client else ""
    if limiter is not None:
        limiter.check(address, account)
    user = check()
    if limiter is not None:
        (limiter.succeeded if user is not None else limiter.failed)(address, account)
    return user


def _me(request: Request, user: User) -> schemas.Me:
    return schemas.Me(name=user.name, role=user.role, keep_audio=user.keep_audio,
                      recordings_kept=request.app.state.settings.keep_audio and user.keep_audio,
                      has_password=user.has_password)


def _signed_in(request: Request, response: Response, user: User) -> schemas.Me:
    token = _accounts(request).issue(user.id, "cookie", lifetime=SIGN_IN_SECONDS,
                                     label=request.headers.get("user-agent", "")[:100])
    response.set_cookie(value=token, **cookie_options(request.url.scheme == "https"))
    return _me(request, user)


@public.post("/sign-in", response_model=schemas.Me)
def sign_in(body: schemas.SignIn, request: Request, response: Response) -> schemas.Me:
    """Name and password; sets the sign-in cookie."""
    user = _limited(request, body.name.strip().lower(),
                    lambda: _accounts(request).check_password(body.name.strip(), body.password))
    if user is None:
        raise WrongCredentials()
    return _signed_in(request, response, user)


@public.post("/link", response_model=schemas.Me)
def sign_in_by_link(body: schemas.LinkSignIn, request: Request, response: Response) -> schemas.Me:
    """The token of a URL (the printed one of a loopback server, or a participant link's);
    sets the sign-in cookie. The page drops the token from its address afterwards."""
    accounts = _accounts(request)
    user = _limited(request, "<token>", lambda: accounts.follow_link(body.token)
                    or _url_owner(accounts, body.token))
    if user is None:
        raise WrongCredentials("or expired link (ask for a new one)")
    return _signed_in(request, response, user)


def _url_owner(accounts, token: str) -> User | None:
    return accounts.identify(token, kind="url")  # a URL's token, not a cookie's or a script's


@public.post("/sign-up", response_model=schemas.Me, status_code=status.HTTP_201_CREATED)
def sign_up(body: schemas.SignIn, request: Request, response: Response) -> schemas.Me:
    """A new teacher account, if the owner of the server allows it (``--allow-sign-up``)."""
    if not request.app.state.settings.allow_sign_up:
        raise Forbidden("This server does not let visitors make accounts; ask its owner for "
                        "one (`parlance users add NAME`).")
    user = _accounts(request).add(body.name, "teacher", body.password)
    return _signed_in(request, response, user)


@public.post("/token", response_model=schemas.Token)
def api_token(form: Annotated[OAuth2PasswordRequestForm, Depends()],
              request: Request) -> schemas.Token:
    """An API token for a script, from a name and password (form fields ``username``,
    ``password``). Send it as ``Authorization: Bearer TOKEN``."""
    name = form.username.strip()
    user = _limited(request, name.lower(),
                    lambda: _accounts(request).check_password(name, form.password))
    if user is None:
        raise WrongCredentials()
    token = _accounts(request).issue(user.id, "api", lifetime=API_TOKEN_SECONDS, label="POST /api/auth/token")
    return schemas.Token(access_token=token, expires_in=API_TOKEN_SECONDS)


@signed_in.post("/auth/sign-out", status_code=status.HTTP_204_NO_CONTENT)
def sign_out(request: Request, who: Who) -> Response:
    """Revokes the credential this request carries (the cookie, or the API token)."""
    token = request.app.state.identity.token_of(request.headers, request.cookies)
    if token and request.app.state.settings.auth:
        _accounts(request).revoke(token)
    response = Response(status_code=status.HTTP_204_NO_CONTENT)
    options = cookie_options(request.url.scheme == "https")
    response.delete_cookie(options["key"], path="/", secure=options["secure"], httponly=True,
                           samesite="lax")
    return response


@signed_in.get("/me", response_model=schemas.Me)
def me(request: Request, who: Who) -> schemas.Me:
    return _me(request, who.user)


@signed_in.patch("/me", response_model=schemas.Me)
def update_me(body: schemas.MeUpdate, request: Request, who: Who) -> schemas.Me:
    return _me(request, _accounts(request).set_keep_audio(who.user.id, body.keep_audio))


@signed_in.delete("/me/data", response_model=schemas.DataDeleted)
def delete_my_data(request: Request, who: Who) -> schemas.DataDeleted:
    """Every session of mine, with its recordings, and every word model I saved: gone from
    the database file (its freed pages are overwritten). The account itself stays."""
    return schemas.DataDeleted(sessions=request.app.state.service.delete_all(who.user.id))
