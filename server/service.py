"""The teaching service: what the routes call. It joins `sessions` (storage), `learner`
(the algorithm) and `speech` (recording -> signal), and owns the threads' locks.

One learner per session lives in memory and is rebuilt by replaying the stored steps when it
is missing (after a restart, or evicted), so a session's belief is a pure function of its
stored steps. The robot's randomness is seeded per step (``default_rng([seed, n])``), so the
replayed robot chose exactly what the original did.

Answering step n (paper Fig. 2, Alg. 2): validate, turn the recording into a signal, then under
the session's lock check that step n is still pending, let the learner observe it, choose and
perform step n+1's action, and commit both in one transaction before answering.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from learner.frames import FRAMES
from learner.planning import plan
from learner.world import ACTIONS, State, default_world
from sessions import NewStep, Pending, SessionRecord, SessionStore, StepConflict
from sessions.archive import Archive, read_archive, write_archive
from server import schemas
from speech.params import N_BASE

TOP_GOALS = 5
MAX_CACHED_LEARNERS = 32
MODALITIES = ("words", "buttons", "both")


class BadRequest(ValueError):
    """Input the service refuses (a 422 with this message)."""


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
    ``scene`` (optional) is told about every move of the robot.
    """

    def __init__(self, store: SessionStore, extractor, scene=None,
                 learner_factory: Callable | None = None):
        self.store = store
        self.extractor = extractor
        self.scene = scene
        self.world = default_world()
        self._learner_factory = learner_factory or _make_learner
        self._learners: OrderedDict[str, object] = OrderedDict()
        self._locks: dict[str, threading.Lock] = {}
        self._guard = threading.Lock()

    # --- sessions -------------------------------------------------------------------------

    def create(self, req: schemas.SessionCreate) -> schemas.Session:
        frame = FRAMES[req.frame]
        secret = None if req.secret_goal is None else self._state_index(req.secret_goal)
        seed = int(req.seed) if req.seed is not None else int(np.random.SeedSequence().entropy % 2**63)
        reused_model_id = None
        reused = None
        if req.reuse_from is not None:
            if req.modality == "buttons":
                raise BadRequest("A buttons-only session has no words to reuse; choose the "
                                 "modality 'words' or 'both' to reuse a session's words.")
            reused_model_id, reused = self._reuse(req.reuse_from, frame.name)
        rng = np.random.default_rng([seed, 0])
        start = int(rng.integers(self.world.n_states))
        while secret is not None and start == secret:
            start = int(rng.integers(self.world.n_states))
        learner = self._learner_factory(frame.name, req.modality, reused)
        action = int(learner.choose_action(start, rng))
        pending = Pending(start, action, int(self.world.next_state[start, action]))
        record = self.store.create(
            frame=frame.name, modality=req.modality, seed=seed, start_state=start,
            pending=pending, name=req.name, secret_goal=secret, reused_from=req.reuse_from,
            reused_model_id=reused_model_id,
        )
        self._remember(record.id, learner)
        self._show(record, pending)
        return self._view(record, learner)

    def list(self) -> list[schemas.SessionSummary]:
        confidences = self.store.last_confidences()
        return [
            schemas.SessionSummary(
                id=r.id, name=r.name, frame=r.frame, modality=r.modality, step=r.step,
                reused_from=r.reused_from, confidence=confidences.get(r.id), created=r.created,
                updated=r.updated,
            )
            for r in self.store.list()
        ]

    def get(self, session_id: str) -> schemas.Session:
        with self._lock(session_id):
            record = self.store.get(session_id)
            return self._view(record, self._learner(record))

    def rename(self, session_id: str, name: str) -> schemas.Session:
        with self._lock(session_id):
            record = self.store.rename(session_id, name)
            return self._view(record, self._learner(record))

    def delete(self, session_id: str) -> None:
        with self._lock(session_id):
            self.store.delete(session_id)
            self._forget(session_id)
        if self.scene is not None and hasattr(self.scene, "forget"):
            self.scene.forget(session_id)

    # --- teaching -------------------------------------------------------------------------

    def answer(self, session_id: str, step: int, recording: Recording | None,
               button: str | None) -> schemas.Session:
        """The teacher's answer to pending step ``step``: a recording, a button, or both."""
        record = self.store.get(session_id)
        frame = FRAMES[record.frame]
        uses_words, uses_buttons = _inputs(record.modality)
        if recording is None and button is None:
            raise BadRequest("Answer with a recording ('audio'), a button ('button'), or both.")
        if button is not None:
            if not uses_buttons:
                raise BadRequest("This session is taught with words only; record a word "
                                 "instead of pressing a button.")
            if button not in frame.meanings:
                raise BadRequest(f"'{button}' is not a button of the {frame.name} frame; use "
                                 f"{_or(frame.meanings)}.")
        if recording is not None and not uses_words:
            raise BadRequest("This session is taught with buttons only; press "
                             f"{_or(frame.meanings)} instead of sending a recording.")
        if step != record.step:  # cheap early answer; checked again under the lock
            raise StepConflict(session_id, expected=record.step, given=step)
        signal = None if recording is None else self.extractor.signal(recording.data)

        with self._lock(session_id):
            record = self.store.get(session_id)
            if step != record.step:
                raise StepConflict(session_id, expected=record.step, given=step)
            learner = self._learner(record)
            p = record.pending
            try:
                learner.observe(p.previous_state, p.action, p.state, signal=signal, button=button)
                q = learner.posterior()
                rng = np.random.default_rng([record.seed, step + 1])
                action = int(learner.choose_action(p.state, rng))
                pending = Pending(p.state, action, int(self.world.next_state[p.state, action]))
                new = NewStep(
                    n=step, previous_state=p.previous_state, action=p.action, state=p.state,
                    button=button, signal=signal,
                    audio=None if recording is None else recording.data,
                    audio_type=None if recording is None else recording.content_type,
                    time=time.time(), confidence=float(q.max()),
                    secret_p=None if record.secret_goal is None else float(q[record.secret_goal]),
                )
                record = self.store.record_step(session_id, new, pending)
            except BaseException:
                self._forget(session_id)  # the learner may be ahead of the store: rebuild it
                raise
            view = self._view(record, learner, q)
        self._show(record, pending, int(np.argmax(q)))
        return view

    def show_goal(self, session_id: str) -> schemas.Session:
        """"Show me": the robot plans from where it is to its most likely goal and goes there,
        then chooses its next action from the goal (which the teacher answers as usual)."""
        with self._lock(session_id):
            record = self.store.get(session_id)
            learner = self._learner(record)
            goal = int(learner.best_goal())
            start = record.pending.state
            actions = plan(self.world, start, goal)
            rng = np.random.default_rng([record.seed, record.step, record.shows + 1])
            action = int(learner.choose_action(goal, rng))
            pending = Pending(goal, action, int(self.world.next_state[goal, action]))
            record = self.store.move(session_id, record.step, pending)
            view = self._view(record, learner)
        ghost = goal if record.step > 0 else None
        if self.scene is not None:
            state = start
            for a in actions:
                nxt = int(self.world.next_state[state, a])
                self.scene.show(session_id, state, a, nxt, ghost)
                state = nxt
        self._show(record, pending, ghost)
        view.shown = schemas.Shown(
            start=self._state(start), actions=[ACTIONS[a] for a in actions], goal=self._state(goal)
        )
        return view

    def steps(self, session_id: str) -> list[schemas.Step]:
        with self._lock(session_id):
            record = self.store.get(session_id)
            steps = self.store.steps(session_id)
            learner = self._learner(record)
            meanings = FRAMES[record.frame].meanings
            z = np.asarray(learner.step_meanings()) if steps else np.zeros((0, len(meanings)))
        out = []
        for s, row in zip(steps, z):
            out.append(schemas.Step(
                n=s.n, action=ACTIONS[s.action], previous_state=self._state(s.previous_state),
                state=self._state(s.state), button=s.button, has_audio=s.has_audio,
                audio_url=f"/api/sessions/{session_id}/steps/{s.n}/audio" if s.has_audio else None,
                meaning=meanings[int(np.argmax(row))],
                meaning_p={m: float(v) for m, v in zip(meanings, row)},
                confidence=s.confidence, secret_p=s.secret_p, time=s.time,
            ))
        return out

    def audio(self, session_id: str, n: int) -> Recording:
        data, content_type = self.store.audio(session_id, n)
        return Recording(data, content_type)

    # --- export / import ------------------------------------------------------------------

    def export(self, session_id: str) -> tuple[str, bytes]:
        """(file name, zip bytes) of one session."""
        with self._lock(session_id):
            record = self.store.get(session_id)
            steps = self.store.steps(session_id)
            recordings = self.store.recordings(session_id)
            model = None if record.reused_model_id is None else self.store.model(record.reused_model_id)
        return f"parlance-session-{record.id}.zip", write_archive(record, steps, recordings, model)

    def import_archive(self, data: bytes) -> schemas.Session:
        """A new session (new id) from an exported zip; it replays to the same belief."""
        archive = read_archive(data)
        record, reused = self._check_archive(archive)
        learner = self._learner_factory(record.frame, record.modality, reused)
        steps = []
        for s in archive.steps:
            try:
                learner.observe(s.previous_state, s.action, s.state, signal=s.signal,
                                button=s.button)
            except ValueError as exc:
                raise BadRequest(f"Step {s.n} of the archive cannot be replayed: {exc}") from exc
            q = learner.posterior()
            steps.append(NewStep(
                n=s.n, previous_state=s.previous_state, action=s.action, state=s.state,
                button=s.button, signal=s.signal, audio=s.audio, audio_type=s.audio_type,
                time=s.time, confidence=float(q.max()),
                secret_p=None if record.secret_goal is None else float(q[record.secret_goal]),
            ))
        stored = self.store.insert_imported(record=record, steps=steps, model=archive.model)
        self._remember(stored.id, learner)
        self._show(stored, stored.pending, learner.best_goal() if stored.step else None)
        return self._view(stored, learner)

    def _check_archive(self, archive: Archive) -> tuple[SessionRecord, object]:
        r = archive.record
        if r.frame not in FRAMES:
            raise BadRequest(f"The archive's frame '{r.frame}' is not feedback or guidance.")
        if r.modality not in MODALITIES:
            raise BadRequest(f"The archive's modality '{r.modality}' is not words, buttons or both.")
        frame = FRAMES[r.frame]
        n = self.world.n_states
        moves = [(s.previous_state, s.action, s.state) for s in archive.steps]
        moves.append((r.pending.previous_state, r.pending.action, r.pending.state))
        for i, (a, act, b) in enumerate(moves):
            if not (0 <= a < n and 0 <= b < n and 0 <= act < len(ACTIONS)) \
                    or self.world.next_state[a, act] != b:
                raise BadRequest(f"Step {i} of the archive is not a move of the robot's world.")
        if r.secret_goal is not None and not 0 <= r.secret_goal < n:
            raise BadRequest("The archive's secret goal is not a state of the robot's world.")
        for s in archive.steps:
            if s.signal is not None and s.signal.shape != (N_BASE,):
                raise BadRequest(f"Step {s.n} of the archive has a signal of {s.signal.size} "
                                 f"values; a signal has {N_BASE}.")
            if s.signal is None and s.button is None:
                raise BadRequest(f"Step {s.n} of the archive has neither a signal nor a button.")
            if s.button is not None and s.button not in frame.meanings:
                raise BadRequest(f"Step {s.n} of the archive has a button '{s.button}' that the "
                                 f"{frame.name} frame does not know.")
        reused = None
        if archive.model is not None:
            if archive.model.get("frame") != r.frame:
                raise BadRequest("The archive's reused instruction model is for another frame.")
            try:
                reused = _reused_from_dict(archive.model["model"])
            except (KeyError, TypeError, ValueError) as exc:
                raise BadRequest(f"The archive's reused instruction model is malformed: {exc}") from exc
        new_id = _new_id(self.store)
        record = SessionRecord(
            id=new_id, name=r.name, frame=r.frame, modality=r.modality, seed=r.seed,
            start_state=r.start_state, secret_goal=r.secret_goal, reused_from=r.reused_from,
            reused_model_id=None, step=r.step, pending=r.pending, shows=r.shows,
            created=r.created, updated=r.updated,
        )
        return record, reused

    # --- learners -------------------------------------------------------------------------

    def _reuse(self, source_id: str, frame: str) -> tuple[int, object]:
        """Save the instruction model of the source session's most likely hypothesis and
        return (its id, the frozen model)."""
        if not self.store.exists(source_id):
            raise BadRequest(f"There is no session '{source_id}' to reuse the words of.")
        with self._lock(source_id):
            source = self.store.get(source_id)
            if source.frame != frame:
                raise BadRequest(f"Session '{source_id}' was taught in the {source.frame} frame; "
                                 f"its words cannot be reused in a {frame} session.")
            if source.modality == "buttons":
                raise BadRequest(f"Session '{source_id}' was taught with buttons only; it has "
                                 "no words to reuse.")
            if not any(s.signal is not None for s in self.store.steps(source_id)):
                raise BadRequest(f"Session '{source_id}' has no recorded words yet; teach it "
                                 "some steps with words before reusing it.")
            learner = self._learner(source)
            goal = int(learner.best_goal())
            model = learner.reusable_model()
        model_dict = model.to_dict()
        model_id = self.store.save_model(frame=frame, model=model_dict, source_session=source_id,
                                         goal=goal)
        return model_id, _reused_from_dict(model_dict)

    def _learner(self, record: SessionRecord):
        """The session's learner, replayed from the store when not in memory (call under the
        session's lock)."""
        with self._guard:
            learner = self._learners.get(record.id)
            if learner is not None:
                self._learners.move_to_end(record.id)
        if learner is not None and learner.n_steps == record.step:
            return learner
        reused = None
        if record.reused_model_id is not None:
            reused = _reused_from_dict(self.store.model(record.reused_model_id)["model"])
        learner = self._learner_factory(record.frame, record.modality, reused)
        for s in self.store.steps(record.id):
            learner.observe(s.previous_state, s.action, s.state, signal=s.signal, button=s.button)
        self._remember(record.id, learner)
        return learner

    def _remember(self, session_id: str, learner) -> None:
        with self._guard:
            self._learners[session_id] = learner
            self._learners.move_to_end(session_id)
            while len(self._learners) > MAX_CACHED_LEARNERS:
                self._learners.popitem(last=False)

    def _forget(self, session_id: str) -> None:
        with self._guard:
            self._learners.pop(session_id, None)

    def _lock(self, session_id: str) -> threading.Lock:
        with self._guard:
            return self._locks.setdefault(session_id, threading.Lock())

    # --- views ----------------------------------------------------------------------------

    def _state(self, index: int) -> schemas.StateOut:
        return schemas.StateOut(index=int(index), **self.world.decode(int(index)).to_dict())

    def _state_index(self, value: int | schemas.StateIn) -> int:
        if isinstance(value, int):
            if not 0 <= value < self.world.n_states:
                raise BadRequest(f"The secret goal {value} is not a state; states are numbered "
                                 f"0 to {self.world.n_states - 1}.")
            return value
        state = State(arm=value.arm, held=value.held,
                      stacks=tuple(tuple(s) for s in value.stacks))
        try:
            return self.world.encode(state)
        except ValueError:
            raise BadRequest("The secret goal is not a possible state: each of the three cubes "
                             "appears exactly once (held or in a stack) and a stack holds at "
                             "most two cubes.") from None

    def _view(self, record: SessionRecord, learner, q: np.ndarray | None = None) -> schemas.Session:
        q = np.asarray(learner.posterior() if q is None else q)
        top = np.argsort(-q, kind="stable")[:TOP_GOALS]
        uses_words, uses_buttons = _inputs(record.modality)
        history = self.store.history(record.id)
        secret = record.secret_goal
        return schemas.Session(
            id=record.id, name=record.name, frame=record.frame, modality=record.modality,
            seed=record.seed, step=record.step,
            previous_state=self._state(record.pending.previous_state),
            action=ACTIONS[record.pending.action], state=self._state(record.pending.state),
            belief=schemas.Belief(
                top=[schemas.GoalProbability(goal=self._state(g), p=float(q[g])) for g in top],
                confidence=float(q[top[0]]),
            ),
            buttons=list(FRAMES[record.frame].meanings) if uses_buttons else [],
            words=uses_words, reused_from=record.reused_from,
            secret_goal=None if secret is None else self._state(secret),
            secret_p=None if secret is None else float(q[secret]),
            belief_history=[schemas.BeliefPoint(step=n + 1, confidence=c, secret_p=p)
                            for n, c, p in history],
            created=record.created, updated=record.updated,
        )

    def _show(self, record: SessionRecord, pending: Pending, ghost: int | None = None) -> None:
        """Animate the robot's move; the ghost is the robot's most likely goal (none before the
        first answer, when every goal is equally likely)."""
        if self.scene is not None:
            self.scene.show(record.id, pending.previous_state, pending.action, pending.state,
                            ghost)


def _inputs(modality: str) -> tuple[bool, bool]:
    """(accepts words, accepts buttons) for a modality."""
    return modality in ("words", "both"), modality in ("buttons", "both")


def _or(options) -> str:
    options = [f"'{o}'" for o in options]
    return ", ".join(options[:-1]) + " or " + options[-1]


def _new_id(store: SessionStore) -> str:
    import uuid

    while True:
        candidate = uuid.uuid4().hex[:12]
        if not store.exists(candidate):
            return candidate


def _make_learner(frame: str, modality: str, reused):
    from learner.agent import Learner, LearnerConfig

    uses_words, uses_buttons = _inputs(modality)
    config = LearnerConfig(frame=frame, use_words=uses_words, use_buttons=uses_buttons)
    return Learner(config, reused=reused)


def _reused_from_dict(d: dict):
    from learner.reuse import ReusedModel

    return ReusedModel.from_dict(d)
