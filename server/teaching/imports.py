"""Importing an exported session: check the archive against the robot's world, then replay
its steps so that the stored confidences are this Parlance's own."""

from __future__ import annotations

from collections.abc import Callable

from parlance.learner.agent import AUTO
from parlance.learner.frames import FRAMES
from parlance.learner.selection import STRATEGIES
from parlance.learner.world import ACTIONS, World
from parlance.server.teaching.errors import BadRequest
from parlance.server.teaching.views import buttons_of
from parlance.sessions import NewStep, SessionRecord
from parlance.sessions.archive import Archive
from parlance.speech.params import N_BASE

MODALITIES = ("words", "buttons", "both")


def check_archive(archive: Archive, world: World, new_id: str,
                  reused_model: Callable) -> tuple[SessionRecord, object]:
    """(the record to store under ``new_id``, the reused instruction model or None);
    `BadRequest` naming the first thing the world or the frame does not allow."""
    r = archive.record
    if r.frame not in FRAMES and r.frame != AUTO:
        raise BadRequest(f"The archive's frame '{r.frame}' is not auto, feedback or guidance.")
    if r.modality not in MODALITIES:
        raise BadRequest(f"The archive's modality '{r.modality}' is not words, buttons or both.")
    if r.action_selection is not None and r.action_selection not in STRATEGIES:
        raise BadRequest(f"The archive's action selection '{r.action_selection}' is not one of "
                         f"{', '.join(STRATEGIES)}.")
    buttons = buttons_of(r.frame)
    n = world.n_states
    moves = [(s.previous_state, s.action, s.state) for s in archive.steps]
    moves.append((r.pending.previous_state, r.pending.action, r.pending.state))
    for i, (a, act, b) in enumerate(moves):
        if not (0 <= a < n and 0 <= b < n and 0 <= act < len(ACTIONS)) \
                or world.next_state[a, act] != b:
            raise BadRequest(f"Step {i} of the archive is not a move of the robot's world.")
    if r.secret_goal is not None and not 0 <= r.secret_goal < n:
        raise BadRequest("The archive's secret goal is not a state of the robot's world.")
    for s in archive.steps:
        if s.signal is not None and s.signal.shape != (N_BASE,):
            raise BadRequest(f"Step {s.n} of the archive has a signal of {s.signal.size} "
                             f"values; a signal has {N_BASE}.")
        if s.signal is None and s.button is None:
            raise BadRequest(f"Step {s.n} of the archive has neither a signal nor a button.")
        if s.button is not None and s.button not in buttons:
            unknown = "no frame knows" if r.frame == AUTO else f"the {r.frame} frame does not know"
            raise BadRequest(f"Step {s.n} of the archive has a button '{s.button}' that "
                             f"{unknown}.")
    reused = None
    if archive.model is not None:
        if archive.model.get("frame") != r.frame:
            raise BadRequest("The archive's reused instruction model is for another frame.")
        try:
            reused = reused_model(archive.model["model"])
        except (KeyError, TypeError, ValueError) as exc:
            raise BadRequest(f"The archive's reused instruction model is malformed: {exc}") from exc
    record = SessionRecord(
        id=new_id, name=r.name, frame=r.frame, modality=r.modality, seed=r.seed,
        start_state=r.start_state, secret_goal=r.secret_goal, reused_from=r.reused_from,
        reused_model_id=None, step=r.step, pending=r.pending, shows=r.shows,
        created=r.created, updated=r.updated, action_selection=r.action_selection,
    )
    return record, reused


def replay_archive(archive: Archive, record: SessionRecord, learner) -> list[NewStep]:
    """Feed the archive's steps to a fresh ``learner``; the steps to store, each with the
    confidence (and secret goal's probability) this learner has after it."""
    steps = []
    for s in archive.steps:
        try:
            learner.observe(s.previous_state, s.action, s.state, signal=s.signal, button=s.button)
        except ValueError as exc:
            raise BadRequest(f"Step {s.n} of the archive cannot be replayed: {exc}") from exc
        q = learner.posterior()
        steps.append(NewStep(
            n=s.n, previous_state=s.previous_state, action=s.action, state=s.state,
            button=s.button, signal=s.signal, audio=s.audio, audio_type=s.audio_type,
            time=s.time, confidence=float(q.max()),
            secret_p=None if record.secret_goal is None else float(q[record.secret_goal]),
        ))
    return steps
