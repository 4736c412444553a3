"""Request and response shapes of sign-in, accounts and studies (pydantic, so /docs shows them)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from parlance.sessions.accounts import MAX_NAME

MAX_PASSWORD = 1024
"""Longer passwords are refused before hashing (argon2 would hash megabytes if asked)."""


class SignIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=MAX_NAME)
    password: str = Field(min_length=1, max_length=MAX_PASSWORD)


class LinkSignIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    token: str = Field(min_length=1, max_length=200, description="The `token` of a URL: the "
                       "one `parlance serve` printed, or a participant link's.")


class Me(BaseModel):
    name: str
    role: str = Field(description="teacher, researcher or participant.")
    keep_audio: bool = Field(description="This account's setting: keep my recordings.")
    recordings_kept: bool = Field(description="Whether recordings are kept for this account "
                                  "now (the server's --keep-audio and the account's setting).")
    has_password: bool


class MeUpdate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    keep_audio: bool = Field(description="False: keep no recordings of mine from now on, only "
                             "their 20 numbers (learning and reuse still work, playback is off).")


class DataDeleted(BaseModel):
    sessions: list[str] = Field(description="The ids of the sessions deleted.")


class Token(BaseModel):
    access_token: str = Field(description="Send it as `Authorization: Bearer TOKEN`.")
    token_type: str = "bearer"
    expires_in: int = Field(description="Seconds until it stops working.")


class AuthConfig(BaseModel):
    """What the page needs to know before anyone signs in."""

    sign_up: bool = Field(description="Whether anyone may make an account (POST /api/auth/sign-up).")
    loopback: bool = Field(description="A loopback server: its printed URL signs its owner in.")
    keep_audio: bool = Field(description="Whether this server keeps recordings at all.")


class LinkCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    label: str | None = Field(None, max_length=100, description="For you: e.g. 'P07, tablet 2'.")


class LinkOut(BaseModel):
    id: int
    participant: str = Field(description="The participant's account (their sessions are theirs).")
    label: str | None
    created: float
    revoked: float | None
    url: str | None = Field(None, description="Only in the answer that made the link: the URL "
                            "to give the participant (the server keeps only its hash).")
