"""Studies, for researchers: every session (list, one zip, one CSV of every step) and the
participant links that sign a participant in without a password, to their own sessions only.
A researcher reads and deletes any session through the ordinary session routes too (the
authorizer lets them); they teach only their own."""

from __future__ import annotations

import time

from fastapi import APIRouter, Depends, Request, Response, status

from parlance.server.auth import schemas as auth_schemas
from parlance.server.http.access import DOCUMENTED, Researcher, researcher
from parlance.server.teaching import schemas, study
from parlance.sessions import Link

router = APIRouter(prefix="/api/study", tags=["studies"],
                   dependencies=[Depends(researcher), *DOCUMENTED])
_PROBLEMS = {403: {"model": schemas.Problem, "description": "Not a researcher."},
             404: {"model": schemas.Problem, "description": "No such link of yours."}}


def _owners(request: Request) -> dict[int, str]:
    return {u.id: u.name for u in request.app.state.service.store.accounts.list()}


@router.get("/sessions", response_model=list[schemas.SessionSummary], responses=_PROBLEMS)
def all_sessions(request: Request) -> list[schemas.SessionSummary]:
    """Every session of every account, with its owner."""
    return study.summaries(request.app.state.service.store, _owners(request))


@router.get("/export", responses={200: {"content": {"application/zip": {}},
            "description": "OWNER/SESSION.zip archives and steps.csv."}, **_PROBLEMS})
def export_all(request: Request) -> Response:
    data = study.export_all(request.app.state.service.store, _owners(request))
    name = time.strftime("parlance-study-%Y%m%d-%H%M%S.zip")
    return Response(content=data, media_type="application/zip",
                    headers={"Content-Disposition": f'attachment; filename="{name}"'})


@router.get("/steps.csv", responses={200: {"content": {"text/csv": {}},
            "description": "One row per answered step of every session."}, **_PROBLEMS})
def steps_csv(request: Request) -> Response:
    return Response(content=study.steps_csv(request.app.state.service.store, _owners(request)),
                    media_type="text/csv; charset=utf-8",
                    headers={"Content-Disposition": 'attachment; filename="parlance-steps.csv"'})


def _link(link: Link, url: str | None = None) -> auth_schemas.LinkOut:
    return auth_schemas.LinkOut(id=link.id, participant=link.participant, label=link.label,
                                created=link.created, revoked=link.revoked, url=url)


@router.post("/links", response_model=auth_schemas.LinkOut, status_code=status.HTTP_201_CREATED,
             responses=_PROBLEMS)
def create_link(body: auth_schemas.LinkCreate, request: Request,
                who: Researcher) -> auth_schemas.LinkOut:
    """A new participant and the URL that signs them in (shown this once: only its hash is
    kept). Give it to one participant; revoke it when their part is done."""
    link, token = request.app.state.service.store.accounts.create_link(who.user.id, body.label)
    return _link(link, f"{str(request.base_url).rstrip('/')}/?token={token}")


@router.get("/links", response_model=list[auth_schemas.LinkOut], responses=_PROBLEMS)
def links(request: Request, who: Researcher) -> list[auth_schemas.LinkOut]:
    """The links this researcher made (their URLs are not kept)."""
    return [_link(k) for k in request.app.state.service.store.accounts.links(who.user.id)]


@router.delete("/links/{link_id}", response_model=auth_schemas.LinkOut, responses=_PROBLEMS)
def revoke_link(link_id: int, request: Request, who: Researcher) -> auth_schemas.LinkOut:
    """The link stops working and its participant is signed out; their sessions stay."""
    return _link(request.app.state.service.store.accounts.revoke_link(link_id, who.user.id))
