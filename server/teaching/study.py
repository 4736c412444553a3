"""What a study needs of every session: one list, one zip of every session's archive, and
one CSV of every answered step (for analysis in a spreadsheet, R or pandas)."""

from __future__ import annotations

import csv
import io
import zipfile

from parlance.learner.world import ACTIONS
from parlance.server.teaching import schemas
from parlance.sessions import SessionStore
from parlance.sessions.archive import write_archive

CSV_COLUMNS = ("session_id", "session_name", "owner", "frame", "modality", "action_selection",
               "secret_goal", "n", "previous_state", "action", "state", "button", "has_audio",
               "confidence", "secret_p", "time") + tuple(f"signal_{i}" for i in range(20))


def summaries(store: SessionStore, owners: dict[int, str]) -> list[schemas.SessionSummary]:
    """Every session, with its owner's name."""
    confidences = store.last_confidences()
    return [schemas.SessionSummary(
        id=r.id, name=r.name, frame=r.frame, modality=r.modality, step=r.step,
        reused_from=r.reused_from, confidence=confidences.get(r.id), created=r.created,
        updated=r.updated, owner=owners.get(r.owner)) for r in store.list()]


def export_all(store: SessionStore, owners: dict[int, str]) -> bytes:
    """A zip of ``OWNER/SESSION.zip`` archives (each importable as it is) and ``steps.csv``."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_STORED) as zf:
        for record in store.list():
            model = None if record.reused_model_id is None else store.model(record.reused_model_id)
            archive = write_archive(record, store.steps(record.id), store.recordings(record.id),
                                    model)
            zf.writestr(f"{owners.get(record.owner, 'no-owner')}/{record.id}.zip", archive)
        zf.writestr("steps.csv", steps_csv(store, owners), compress_type=zipfile.ZIP_DEFLATED)
    return buffer.getvalue()


def steps_csv(store: SessionStore, owners: dict[int, str]) -> str:
    """One row per answered step of every session: states and actions as the world's indices
    and names, the signal's 20 numbers (empty for a button-only answer)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for r in store.list():
        for s in store.steps(r.id):
            signal = [""] * 20 if s.signal is None else [repr(float(v)) for v in s.signal[:20]]
            writer.writerow([r.id, r.name, owners.get(r.owner, ""), r.frame, r.modality,
                             r.action_selection or "egreedy", "" if r.secret_goal is None
                             else r.secret_goal, s.n, s.previous_state, ACTIONS[s.action], s.state,
                             s.button or "", int(s.has_audio), s.confidence,
                             "" if s.secret_p is None else s.secret_p, s.time, *signal])
    return out.getvalue()
