"""The teaching service: what the routes call. It joins `sessions` (storage), `learner`
(the algorithm) and `speech` (recording -> signal), and owns the threads' locks.

One learner per session lives in memory, in this process or in a worker process
(`server.teaching.host`), and is rebuilt by replaying the stored steps when it is missing (after a
restart, an undo, or evicted), so a session's belief is a pure function of its stored steps. The robot's randomness is seeded per step
(``default_rng([seed, n])``), so the replayed robot chose exactly what the original did.

Answering step n (paper Fig. 2, Alg. 2): validate, turn the recording into a signal, then under
the session's lock check that step n is still pending, let the learner observe it, choose and
perform step n+1's action, and commit both in one transaction before answering.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, replace

import numpy as np

from parlance.learner.agent import AUTO
from parlance.learner.planning import plan
from parlance.learner.selection import STRATEGIES
from parlance.learner.world import ACTIONS, default_world
from parlance.server.teaching import schemas
from parlance.server.teaching.errors import BadRequest
from parlance.server.teaching.factory import make_learner, reused_from_dict
from parlance.server.teaching.imports import MODALITIES, check_archive, replay_archive
from parlance.server.teaching.host import LocalHost, reading
from parlance.server.teaching.learners import DEFAULT_MEMORY_BYTES, SessionLocks
from parlance.server.settings import DEFAULT_ACTION_SELECTION
from parlance.server.teaching.views import Views, action_selection_of, buttons_of, inputs
from parlance.sessions import (
    NewStep, Pending, SessionNotFound, SessionRecord, SessionStore, StepConflict,
)
from parlance.sessions.archive import read_archive, write_archive

__all__ = ["BadRequest", "MODALITIES", "Recording", "TeachingService", "content_type_of"]


@dataclass(frozen=True)
class Recording:
    """An uploaded recording: the bytes as sent and the content type we serve them back with."""

    data: bytes
    content_type: str


def content_type_of(data: bytes, declared: str | None) -> str:
    """The recording's type from its magic bytes (browsers often send a vague type)."""
    if data[:4] == b"RIFF" and data[8:12] == b"WAVE":
        return "audio/wav"
    if data[:4] == b"fLaC":
        return "audio/flac"
    if data[:4] == b"OggS":
        return "audio/ogg"
    return declared or "application/octet-stream"


class TeachingService:
    """Sessions of teaching, their learners and the robot's actions.

    ``extractor`` turns recording bytes into a (20,) signal (``speech``'s SignalExtractor);
    ``scene`` (optional) is told about every move of the robot; ``learner_factory(frame,
    modality, reused, action_selection)`` builds a session's empty learner. These make the
    in-process `LocalHost`; ``host`` (a `server.workers.WorkerPool`) replaces it.
    """

    def __init__(self, store: SessionStore, extractor=None, scene=None,
                 learner_factory: Callable | None = None,
                 learner_memory_bytes: int = DEFAULT_MEMORY_BYTES, host=None):
        self.store = store
        self.scene = scene
        self.world = default_world()
        self.views = Views(self.world)
        self._make_learner = learner_factory or make_learner
        self.host = host or LocalHost(store, extractor, self._make_learner, reused_from_dict,
                                      learner_memory_bytes)
        self.learners = getattr(self.host, "learners", None)
        """The learner cache when learners run in this process (None with worker processes)."""
        self.locks = SessionLocks(store)

    # --- sessions -------------------------------------------------------------------------

    def create(self, req: schemas.SessionCreate, owner: int | None = None) -> schemas.Session:
        """A new session of ``owner``; it may reuse the words of ``owner``'s sessions only."""
        frame = req.frame
        selection = req.action_selection or DEFAULT_ACTION_SELECTION
        if selection not in STRATEGIES:
            raise BadRequest(f"'{selection}' is not a way of choosing actions; use "
                             f"{_or(STRATEGIES)}.")
        secret = None if req.secret_goal is None else self.views.state_index(req.secret_goal)
        seed = int(req.seed) if req.seed is not None else int(np.random.SeedSequence().entropy % 2**63)
        reused_model_id = None
        reused = None  # the frozen instruction model, as a dict
        if req.reuse_from is not None:
            if req.modality == "buttons":
                raise BadRequest("A buttons-only session has no words to reuse; choose the "
                                 "modality 'words' or 'both' to reuse a session's words.")
            reused_model_id, reused = self._reuse(req.reuse_from, frame, owner)
            frame = reused["frame"]  # a saved word model carries its frame: the session's
        rng = np.random.default_rng([seed, 0])
        start = int(rng.integers(self.world.n_states))
        while secret is not None and start == secret:
            start = int(rng.integers(self.world.n_states))
        action = self.host.first_action(frame, req.modality, reused, selection, start, rng)
        pending = Pending(start, action, int(self.world.next_state[start, action]))
        record = self.store.create(
            frame=frame, modality=req.modality, seed=seed, start_state=start,
            pending=pending, name=req.name, secret_goal=secret, reused_from=req.reuse_from,
            reused_model_id=reused_model_id, action_selection=selection, owner=owner,
        )
        self._show(record, pending)
        return self._view(record)

    def list(self, owner: int | None = None) -> list[schemas.SessionSummary]:
        confidences = self.store.last_confidences(owner)
        return [
            schemas.SessionSummary(
                id=r.id, name=r.name, frame=r.frame, modality=r.modality, step=r.step,
                reused_from=r.reused_from, confidence=confidences.get(r.id), created=r.created,
                updated=r.updated,
            )
            for r in self.store.list(owner)
        ]

    def get(self, session_id: str) -> schemas.Session:
        with self.locks(session_id):
            return self._view(self.store.get(session_id))

    def rename(self, session_id: str, name: str) -> schemas.Session:
        with self.locks(session_id):
            return self._view(self.store.rename(session_id, name))

    def delete(self, session_id: str) -> None:
        with self.locks(session_id):
            self.store.delete(session_id)
            self._forget(session_id)

    def delete_all(self, owner: int) -> list[str]:
        """Every session and saved word model of ``owner`` ("delete all my data")."""
        with ExitStack() as held:  # no answer to any of them is half-way meanwhile
            for record in sorted(self.store.list(owner), key=lambda r: r.id):
                try:
                    held.enter_context(self.locks(record.id))
                except SessionNotFound:  # deleted meanwhile
                    pass
            deleted = self.store.delete_owned(owner)
            for session_id in deleted:
                self._forget(session_id)
        return deleted

    def _forget(self, session_id: str) -> None:
        self.host.drop(session_id)
        self.locks.drop(session_id)
        if self.scene is not None and hasattr(self.scene, "forget"):
            self.scene.forget(session_id)

    # --- teaching -------------------------------------------------------------------------

    def answer(self, session_id: str, step: int, recording: Recording | None,
               button: str | None, timings: dict | None = None,
               keep_audio: bool = True) -> schemas.Session:
        """The teacher's answer to pending step ``step``: a recording, a button, or both.
        ``keep_audio=False`` stores the recording's signal only, not its bytes."""
        clock = time.perf_counter()
        record = self.store.get(session_id)
        buttons = buttons_of(record.frame)
        uses_words, uses_buttons = inputs(record.modality)
        if recording is None and button is None:
            raise BadRequest("Answer with a recording ('audio'), a button ('button'), or both.")
        if button is not None:
            if not uses_buttons:
                raise BadRequest("This session is taught with words only; record a word "
                                 "instead of pressing a button.")
            if button not in buttons:
                what = "a known button" if record.frame == AUTO else \
                    f"a button of the {record.frame} frame"
                raise BadRequest(f"'{button}' is not {what}; use {_or(buttons)}.")
        if recording is not None and not uses_words:
            raise BadRequest("This session is taught with buttons only; press "
                             f"{_or(buttons)} instead of sending a recording.")
        if step != record.step:  # cheap early answer; checked again under the lock
            raise StepConflict(session_id, expected=record.step, given=step)
        signal = None if recording is None else self.host.signal(recording.data)
        parts = {"decode": time.perf_counter() - clock}

        with self.locks(session_id):
            clock = time.perf_counter()
            with self.store.reading():  # one connection for both
                record = self.store.get(session_id)
                history = self.store.history(session_id)
            if step != record.step:
                raise StepConflict(session_id, expected=record.step, given=step)
            p = record.pending
            rng = np.random.default_rng([record.seed, step + 1])
            answered_at = time.time()
            q, unknown, action, said = self.host.answer(record, signal, button, rng, answered_at)
            try:
                pending = Pending(p.state, action, int(self.world.next_state[p.state, action]))
                new = NewStep(
                    n=step, previous_state=p.previous_state, action=p.action, state=p.state,
                    button=button, signal=signal,
                    audio=None if recording is None or not keep_audio else recording.data,
                    audio_type=None if recording is None or not keep_audio
                    else recording.content_type,
                    time=answered_at, confidence=float(q.max()),
                    secret_p=None if record.secret_goal is None else float(q[record.secret_goal]),
                )
                parts["learner"] = time.perf_counter() - clock
                clock = time.perf_counter()
                record = self.store.record_step(session_id, new, pending)
                parts["commit"] = time.perf_counter() - clock
            except BaseException:
                self.host.forget(session_id)  # the learner is ahead of the store
                raise
            clock = time.perf_counter()
            # nothing after the commit reads the store: an answer committed is answered
            history.append((step, new.confidence, new.secret_p))
            view = self._view(record, (q, unknown, said), history)
        self._show(record, pending, int(np.argmax(q)))
        parts["view"] = time.perf_counter() - clock
        if timings is not None:
            timings.update(parts)
        return view

    def undo(self, session_id: str, step: int) -> schemas.Session:
        """Withdraw the latest answer (``step`` must be the session's current step): the step
        and its recording are deleted, its move is pending again, and the learner is rebuilt
        from the steps that remain, so its belief is that of a session never given the answer."""
        with self.locks(session_id):
            record = self.store.undo(session_id, step)
            self.host.forget(session_id)
            q, unknown, said = self.host.belief(record)
            view = self._view(record, (q, unknown, said))
        self._show(record, record.pending, int(np.argmax(q)) if record.step else None)
        return view

    def show_goal(self, session_id: str) -> schemas.Session:
        """"Show me": the robot plans from where it is to its most likely goal and goes there,
        then chooses its next action from the goal (which the teacher answers as usual)."""
        with self.locks(session_id):
            with self.store.reading():
                record = self.store.get(session_id)
                history = self.store.history(session_id)
            rng = np.random.default_rng([record.seed, record.step, record.shows + 1])
            goal, action = self.host.show(record, rng)
            belief = self.host.belief(record)  # a move changes no step: the same belief after it
            start = record.pending.state
            actions = plan(self.world, start, goal)
            pending = Pending(goal, action, int(self.world.next_state[goal, action]))
            record = self.store.move(session_id, record.step, pending)
            view = self._view(record, belief, history)  # nothing read after the commit
        ghost = goal if record.step > 0 else None
        if self.scene is not None:
            state = start
            for a in actions:
                nxt = int(self.world.next_state[state, a])
                self.scene.show(session_id, state, a, nxt, ghost)
                state = nxt
        self._show(record, pending, ghost)
        view.shown = schemas.Shown(
            start=self.views.state(start), actions=[ACTIONS[a] for a in actions],
            goal=self.views.state(goal),
        )
        return view

    def steps(self, session_id: str) -> list[schemas.Step]:
        with self.locks(session_id):
            record = self.store.get(session_id)
            steps = self.store.steps(session_id)
            names, z = self.host.meanings(record) if steps else ((), np.zeros((0, 0)))
            mistakes, flagging = self.host.mistakes(record) if steps else (np.zeros(0), False)
        return self.views.steps(record, steps, z, names, mistakes, flagging)

    def audio(self, session_id: str, n: int) -> Recording:
        data, content_type = self.store.audio(session_id, n)
        return Recording(data, content_type)

    # --- export / import ------------------------------------------------------------------

    def export(self, session_id: str) -> tuple[str, bytes]:
        """(file name, zip bytes) of one session."""
        with self.locks(session_id):
            record = self.store.get(session_id)
            steps = self.store.steps(session_id)
            recordings = self.store.recordings(session_id)
            model = None if record.reused_model_id is None else self.store.model(record.reused_model_id)
        return f"parlance-session-{record.id}.zip", write_archive(record, steps, recordings, model)

    def import_archive(self, data: bytes, owner: int | None = None,
                       keep_audio: bool = True) -> schemas.Session:
        """A new session (new id) of ``owner`` from an exported zip; it replays to the same
        belief. ``keep_audio=False`` keeps the signals only."""
        archive = read_archive(data)
        if not keep_audio:
            archive = replace(archive, steps=[replace(s, audio=None, audio_type=None)
                                              for s in archive.steps])
        record, reused = check_archive(archive, self.world, _new_id(self.store), reused_from_dict)
        record = replace(record, owner=owner)
        learner = self._make_learner(record.frame, record.modality, reused,
                                     action_selection_of(record))
        steps = replay_archive(archive, record, learner)
        stored = self.store.insert_imported(record=record, steps=steps, model=archive.model)
        self._show(stored, stored.pending, learner.best_goal() if stored.step else None)
        return self._view(stored, (learner.posterior(), learner.unknown_probability(),
                                   reading(learner)))

    # --- learners -------------------------------------------------------------------------

    def _reuse(self, source_id: str, frame: str, owner: int | None) -> tuple[int, dict]:
        """Save the instruction model of the source session's most likely hypothesis and
        return (its id, the model as a dict, which names its frame). Only ``owner``'s sessions
        can be reused (another teacher's words come only through export and import). Words
        whose frame the robot is still working out are refused, with what to do: frozen in a
        guessed frame they would misread every word of the new session, with no sign why."""
        try:
            self.store.get(source_id, owner=owner)
        except SessionNotFound:
            raise BadRequest(f"There is no session '{source_id}' to reuse the words of.") from None
        with self.locks(source_id):
            source = self.store.get(source_id)
            _same_frame(source_id, source.frame, frame)
            if source.modality == "buttons":
                raise BadRequest(f"Session '{source_id}' was taught with buttons only; it has "
                                 "no words to reuse.")
            if not any(s.signal is not None for s in self.store.steps(source_id)):
                raise BadRequest(f"Session '{source_id}' has no recorded words yet; teach it "
                                 "some steps with words before reusing it.")
            goal, model_dict, settled, frames = self.host.reusable(source)
            if settled is None:
                shares = ", ".join(f"{name} {p:.0%}" for name, p in frames.items())
                raise BadRequest(f"The robot has not yet worked out how you teach in session "
                                 f"'{source_id}' ({shares}), so its words cannot be reused yet; "
                                 "keep teaching it until it says which way you teach.")
            _same_frame(source_id, model_dict["frame"], frame)
        model_id = self.store.save_model(frame=model_dict["frame"], model=model_dict,
                                         source_session=source_id, goal=goal, owner=owner)
        return model_id, model_dict

    def _view(self, record: SessionRecord,
              belief: tuple[np.ndarray, float, dict] | None = None,
              history: list[tuple[int, float, float | None]] | None = None) -> schemas.Session:
        """``belief``: (q, unknown, reading) as the host's `belief` or `answer` gave them
        (asked of the host when not given); ``history``: the store's (read when not given)."""
        q, unknown, said = self.host.belief(record) if belief is None else belief
        if history is None:
            history = self.store.history(record.id)
        return self.views.session(record, np.asarray(q), unknown, history, said)

    def _show(self, record: SessionRecord, pending: Pending, ghost: int | None = None) -> None:
        """Animate the robot's move; the ghost is the robot's most likely goal (none before the
        first answer, when every goal is equally likely)."""
        if self.scene is not None:
            self.scene.show(record.id, pending.previous_state, pending.action, pending.state,
                            ghost)


def _same_frame(source_id: str, taught: str, wanted: str) -> None:
    """Words are reused in the frame they were taught in; ``auto`` on either side is no
    conflict (the new session takes the words' frame)."""
    if AUTO not in (taught, wanted) and taught != wanted:
        raise BadRequest(f"Session '{source_id}' was taught in the {taught} frame; "
                         f"its words cannot be reused in a {wanted} session.")


def _or(options) -> str:
    options = [f"'{o}'" for o in options]
    return ", ".join(options[:-1]) + " or " + options[-1]


def _new_id(store: SessionStore) -> str:
    while True:
        candidate = uuid.uuid4().hex[:12]
        if not store.exists(candidate):
            return candidate
