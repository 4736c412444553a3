"""A session as a zip: ``manifest.json`` (everything but the recordings) + ``audio/NNNNN.ext``.

The manifest is the stored rows as JSON: states and actions as indices, signals as lists of
floats, so an imported session replays to exactly the same belief without decoding any audio.
Reading checks the structure and the sizes (a zip can claim to unpack to anything); whether the
states and actions make sense in the world is the importer's business.
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from dataclasses import dataclass, replace

import numpy as np

from parlance.sessions.errors import ArchiveError
from parlance.sessions.records import NewStep, Pending, SessionRecord, StepRecord

FORMAT = "parlance-session"
VERSION = 1
MANIFEST = "manifest.json"
MAX_MANIFEST_BYTES = 50 * 2**20
MAX_MEMBER_BYTES = 5 * 2**20
MAX_TOTAL_BYTES = 500 * 2**20
_EXTENSIONS = {"audio/wav": "wav", "audio/x-wav": "wav", "audio/flac": "flac", "audio/ogg": "ogg"}


@dataclass(frozen=True)
class Archive:
    """A session read back from a zip (its id is the one it had where it was exported)."""

    record: SessionRecord
    steps: list[NewStep]
    model: dict | None
    """The reused instruction model: ``{"frame", "goal", "source_session", "model"}``."""


def write_archive(record: SessionRecord, steps: list[StepRecord], recordings: dict[int, bytes],
                  model: dict | None) -> bytes:
    """The zip of one session; ``recordings`` maps step numbers to the uploaded bytes."""
    manifest = {
        "format": FORMAT,
        "version": VERSION,
        "session": {
            "id": record.id, "name": record.name, "frame": record.frame,
            "modality": record.modality, "seed": record.seed, "start_state": record.start_state,
            "secret_goal": record.secret_goal, "reused_from": record.reused_from,
            "step": record.step, "shows": record.shows, "created": record.created,
            "action_selection": record.action_selection,
            "pending": {"previous_state": record.pending.previous_state,
                        "action": record.pending.action, "state": record.pending.state},
        },
        "instruction_model": None if model is None else {
            k: model[k] for k in ("frame", "goal", "source_session", "model")
        },
        "steps": [],
    }
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for s in steps:
            audio_name = None
            if s.n in recordings:
                ext = _EXTENSIONS.get(s.audio_type or "", "bin")
                audio_name = f"audio/{s.n:05d}.{ext}"
                zf.writestr(audio_name, recordings[s.n], compress_type=zipfile.ZIP_STORED)
            manifest["steps"].append({
                "n": s.n, "previous_state": s.previous_state, "action": s.action,
                "state": s.state, "button": s.button,
                "signal": None if s.signal is None else [float(v) for v in s.signal],
                "audio": audio_name, "audio_type": s.audio_type, "time": s.time,
                "confidence": s.confidence, "secret_p": s.secret_p,
            })
        zf.writestr(MANIFEST, json.dumps(manifest, indent=1))
    return buffer.getvalue()


def read_archive(data: bytes) -> Archive:
    """Parse a zip written by `write_archive`. Raises `ArchiveError` with a readable reason."""
    try:
        zf = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, ValueError) as exc:
        raise ArchiveError("This file is not a Parlance session archive (not a zip file).") from exc
    with zf:
        infos = {i.filename: i for i in zf.infolist()}
        if MANIFEST not in infos:
            raise ArchiveError(f"This zip is not a Parlance session archive: it has no {MANIFEST}.")
        if sum(i.file_size for i in infos.values()) > MAX_TOTAL_BYTES:
            raise ArchiveError("This session archive unpacks to more than 500 MB; it is refused.")
        if infos[MANIFEST].file_size > MAX_MANIFEST_BYTES:
            raise ArchiveError("The manifest of this session archive is too large.")
        try:
            manifest = json.loads(zf.read(MANIFEST))
        except (ValueError, zipfile.BadZipFile, OSError) as exc:
            raise ArchiveError(f"The {MANIFEST} of this archive is damaged or not JSON.") from exc
        if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
            raise ArchiveError("This zip is not a Parlance session archive (wrong manifest format).")
        if manifest.get("version") != VERSION:
            raise ArchiveError(
                f"This session archive has format version {manifest.get('version')!r}; this "
                f"Parlance reads version {VERSION}."
            )
        try:
            return _parse(manifest, zf, infos)
        except ArchiveError:
            raise
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ArchiveError(f"The manifest of this session archive is malformed ({exc}).") from exc


def _parse(manifest: dict, zf: zipfile.ZipFile, infos: dict) -> Archive:
    s = manifest["session"]
    pending = s["pending"]
    steps_in = manifest["steps"]
    if not isinstance(steps_in, list):
        raise ArchiveError("The manifest's 'steps' must be a list.")
    steps = []
    for i, st in enumerate(steps_in):
        if _int(st["n"]) != i:
            raise ArchiveError(f"The archive's steps are not numbered 0, 1, 2, ... (step {i}).")
        signal = st.get("signal")
        if signal is not None:
            signal = np.asarray(signal, dtype=np.float64)
            if signal.ndim != 1 or not np.all(np.isfinite(signal)):
                raise ArchiveError(f"Step {i} of the archive has a malformed signal.")
        audio = None
        name = st.get("audio")
        if name is not None:
            if name not in infos:
                raise ArchiveError(f"The archive lacks the recording {name} of step {i}.")
            if infos[name].file_size > MAX_MEMBER_BYTES:
                raise ArchiveError(f"The recording {name} in the archive is larger than 5 MB.")
            audio = zf.read(name)
        button = st.get("button")
        if button is not None and not isinstance(button, str):
            raise ArchiveError(f"Step {i} of the archive has a malformed button.")
        secret_p = st.get("secret_p")
        steps.append(NewStep(
            n=i, previous_state=_int(st["previous_state"]), action=_int(st["action"]),
            state=_int(st["state"]), button=button, signal=signal, audio=audio,
            audio_type=st.get("audio_type") if audio is not None else None,
            time=_float(st["time"]), confidence=_float(st["confidence"]),
            secret_p=None if secret_p is None else _float(secret_p),
        ))
    if _int(s["step"]) != len(steps):
        raise ArchiveError("The archive's session step count does not match its steps.")
    secret = s.get("secret_goal")
    record = SessionRecord(
        id=str(s["id"]), name=str(s["name"]), frame=str(s["frame"]), modality=str(s["modality"]),
        seed=_int(s["seed"]), start_state=_int(s["start_state"]),
        secret_goal=None if secret is None else _int(secret),
        reused_from=None if s.get("reused_from") is None else str(s["reused_from"]),
        reused_model_id=None, step=len(steps),
        pending=Pending(_int(pending["previous_state"]), _int(pending["action"]),
                        _int(pending["state"])),
        shows=_int(s.get("shows", 0)), created=_float(s["created"]), updated=_float(s["created"]),
    )
    action_selection = s.get("action_selection")  # absent in archives written before it
    if action_selection is not None and not isinstance(action_selection, str):
        raise ArchiveError("The archive's action selection is malformed.")
    record = replace(record, action_selection=action_selection)
    model = manifest.get("instruction_model")
    if model is not None:
        if not isinstance(model, dict) or not isinstance(model.get("model"), dict):
            raise ArchiveError("The archive's instruction model is malformed.")
    return Archive(record=record, steps=steps, model=model)


def _int(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ArchiveError(f"expected an integer in the manifest, found {value!r}")
    return value


def _float(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ArchiveError(f"expected a number in the manifest, found {value!r}")
    return float(value)
