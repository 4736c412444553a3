"""Rows of the sessions file and the records they read back as (`sessions.records`): the
column lists the store's queries name, and the conversions both ways."""

from __future__ import annotations

import numpy as np

from parlance.sessions.records import NewStep, Pending, SessionRecord, StepRecord

SESSION_COLUMNS = (
    "id, name, frame, modality, seed, start_state, secret_goal, reused_from, reused_model_id, "
    "step, previous_state, action, state, shows, created, updated, action_selection, owner"
)
SELECT_SESSION = (
    SESSION_COLUMNS + ", (SELECT time FROM steps WHERE session_id = sessions.id AND "
    "n = sessions.step - 1)"
)
"""A session's columns and when its latest step was answered (`SessionRecord.last_answered`)."""
STEP_COLUMNS = (
    "n, previous_state, action, state, button, signal, audio IS NOT NULL, audio_type, time, "
    "confidence, secret_p"
)
INSERT_STEP = (
    "INSERT INTO steps (session_id, n, previous_state, action, state, button, signal, audio, "
    "audio_type, time, confidence, secret_p) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"
)


def opt_int(value) -> int | None:
    return None if value is None else int(value)


def session(row) -> SessionRecord:
    """A session read with `SELECT_SESSION`."""
    (sid, name, frame, modality, seed, start, secret, reused_from, model_id, step, prev, action,
     state, shows, created, updated, action_selection, owner, last_answered) = row
    return SessionRecord(
        id=sid, name=name, frame=frame, modality=modality, seed=int(seed), start_state=int(start),
        secret_goal=secret, reused_from=reused_from, reused_model_id=model_id, step=int(step),
        pending=Pending(int(prev), int(action), int(state)), shows=int(shows),
        created=float(created), updated=float(updated), action_selection=action_selection,
        owner=opt_int(owner),
        last_answered=None if last_answered is None else float(last_answered),
    )


def signal_blob(signal: np.ndarray | None) -> bytes | None:
    if signal is None:
        return None
    return np.ascontiguousarray(signal, dtype="<f8").tobytes()


def step_row(session_id: str, s: NewStep) -> tuple:
    return (session_id, int(s.n), int(s.previous_state), int(s.action), int(s.state), s.button,
            signal_blob(s.signal), s.audio, s.audio_type, float(s.time), float(s.confidence),
            None if s.secret_p is None else float(s.secret_p))


def step(row) -> StepRecord:
    """A stored step; ValueError (naming the step) if its signal is not a vector of numbers."""
    n, prev, action, state, button, signal, has_audio, audio_type, t, conf, secret_p = row
    if signal is not None and (not isinstance(signal, bytes) or len(signal) % 8 or not signal):
        raise ValueError(f"the signal of step {n} is damaged")
    return StepRecord(
        n=int(n), previous_state=int(prev), action=int(action), state=int(state), button=button,
        signal=None if signal is None else np.frombuffer(signal, dtype="<f8").copy(),
        has_audio=bool(has_audio), audio_type=audio_type, time=float(t), confidence=float(conf),
        secret_p=secret_p,
    )
