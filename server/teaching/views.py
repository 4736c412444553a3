"""What the API shows of a session: stored records and a learner's belief, as `schemas`."""

from __future__ import annotations

import numpy as np

from parlance.learner.agent import AUTO
from parlance.learner.frames import FRAMES
from parlance.learner.world import ACTIONS, State, World
from parlance.server.teaching import schemas
from parlance.server.teaching.errors import BadRequest
from parlance.sessions import SessionRecord, StepRecord

TOP_GOALS = 5
FLAG = 0.5  # p(mistake) above which the history flags an answer


def inputs(modality: str) -> tuple[bool, bool]:
    """(accepts words, accepts buttons) for a modality."""
    return modality in ("words", "both"), modality in ("buttons", "both")


def buttons_of(frame: str) -> tuple[str, ...]:
    """The buttons a session in ``frame`` accepts: the frame's meanings, or with the frame
    inferred (``auto``) every frame's, since a button tells its frame (Eq. 6)."""
    if frame == AUTO:
        return tuple(m for f in FRAMES.values() for m in f.meanings)
    return FRAMES[frame].meanings


def action_selection_of(record: SessionRecord) -> str:
    """The session's strategy; sessions stored before it was a choice used "egreedy"."""
    return record.action_selection or "egreedy"


class Views:
    """Turns records and beliefs into the API's shapes (and the API's states into indices)."""

    def __init__(self, world: World):
        self.world = world

    def state(self, index: int) -> schemas.StateOut:
        return schemas.StateOut(index=int(index), **self.world.decode(int(index)).to_dict())

    def state_index(self, value: int | schemas.StateIn) -> int:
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

    def session(self, record: SessionRecord, q: np.ndarray, unknown: float,
                history: list[tuple[int, float, float | None]],
                reading: dict | None = None) -> schemas.Session:
        """``q``: the (624,) mass of each task; ``unknown``: the mass on no task; ``reading``:
        `server.teaching.host.reading` (torn goals, q(frame), the settled frame)."""
        q = np.asarray(q)
        reading = reading or {}
        known = record.frame != AUTO
        top = np.argsort(-q, kind="stable")[:TOP_GOALS]
        uses_words, uses_buttons = inputs(record.modality)
        secret = record.secret_goal
        return schemas.Session(
            id=record.id, name=record.name, frame=record.frame, modality=record.modality,
            seed=record.seed, step=record.step,
            previous_state=self.state(record.pending.previous_state),
            action=ACTIONS[record.pending.action], state=self.state(record.pending.state),
            belief=schemas.Belief(
                top=[schemas.GoalProbability(goal=self.state(g), p=float(q[g])) for g in top],
                confidence=float(q[top[0]]), unknown=float(unknown),
                torn=[schemas.GoalProbability(goal=self.state(g), p=float(q[g]))
                      for g in reading.get("torn", [])],
                torn_count=int(reading.get("torn_count", 0)),
                frames=dict(reading.get("frames", {record.frame: 1.0} if known else {})),
                settled_frame=reading.get("settled", record.frame if known else None),
                reliability=None if reading.get("reliability") is None
                else schemas.TeacherReliability(**reading["reliability"]),
            ),
            buttons=list(buttons_of(record.frame)) if uses_buttons else [],
            words=uses_words, reused_from=record.reused_from,
            action_selection=action_selection_of(record),
            secret_goal=None if secret is None else self.state(secret),
            secret_p=None if secret is None else float(q[secret]),
            belief_history=[schemas.BeliefPoint(step=n + 1, confidence=c, secret_p=p)
                            for n, c, p in history],
            created=record.created, updated=record.updated,
        )

    def steps(self, record: SessionRecord, steps: list[StepRecord], meanings_p: np.ndarray,
              meanings: tuple[str, ...], mistakes: np.ndarray | None = None,
              flagging: bool = False) -> list[schemas.Step]:
        """``meanings_p``: (steps, meanings), the learner's p(meaning | step) over the meanings
        of the frame it reads the teacher in (with the frame inferred, the most likely one);
        ``mistakes``: (steps,) p(the answer was a mistake); ``flagging``: whether the robot
        knows the teacher well enough to flag answers (a flag needs p > FLAG)."""
        mistakes = np.full(len(steps), np.nan) if mistakes is None else np.asarray(mistakes)
        out = []
        for s, row, mistake in zip(steps, meanings_p, mistakes):
            known = s.button is not None and s.signal is None
            out.append(schemas.Step(
                n=s.n, action=ACTIONS[s.action], previous_state=self.state(s.previous_state),
                state=self.state(s.state), button=s.button, has_audio=s.has_audio,
                audio_url=f"/api/sessions/{record.id}/steps/{s.n}/audio" if s.has_audio else None,
                meaning=s.button if known else meanings[int(np.argmax(row))],
                meaning_p={m: float(v) for m, v in zip(meanings, row)}, known=known,
                mistake=float(mistake) if np.isfinite(mistake) else None,
                flagged=bool(flagging and mistake > FLAG),
                confidence=s.confidence, secret_p=s.secret_p, time=s.time,
            ))
        return out

