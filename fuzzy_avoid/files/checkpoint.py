"""Learner checkpoints: the whole state of a :class:`ReinforcementLearner` in two files.

Checkpoints (:func:`save_checkpoint` / :func:`load_checkpoint`) hold the learner's whole
state -- weights, traces, eligibilities, predictions, the last r^, the RNG state, step and
collision counters, accumulated statistics -- as ``STEM.json`` (parameters, counters, RNG
state, caller's metadata) plus ``STEM.STEP.npz`` (arrays; ``np.savez``, read back with
``allow_pickle=False``).  The .npz is written first under a step-specific name, then the
JSON, which names it and its SHA-256, is renamed into place: the JSON is the commit
point, so a crash at any moment leaves the previous checkpoint or the new one, never a
mixture.  A resumed learner continues bit for bit as an uninterrupted one would.
"""

from __future__ import annotations

import hashlib
import io
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.core.reinforcement import ReinforcementLearner
from fuzzy_avoid.errors import CheckpointError
from fuzzy_avoid.files.atomic import atomic_write_bytes, atomic_write_text

#: Format tag of checkpoint files, bumped on any incompatible change.
CHECKPOINT_FORMAT = "fuzzy_avoid.rl_checkpoint/2"
#: Formats this version refuses with a reason (a resumed run would not continue exactly).
_OLD_FORMATS = {
    "fuzzy_avoid.rl_checkpoint/1": "eq. (17)'s speed base was then the constant b_1, now the "
    "initial rule base's speeds; start the run again from its initial rule base",
}


def checkpoint_paths(path: str | Path) -> Path:
    """The JSON file of a checkpoint given as ``STEM``, ``STEM.json`` or ``STEM.npz``."""
    p = Path(path)
    if p.suffix in (".json", ".npz"):
        p = p.with_suffix("")
        if p.suffix and p.suffix[1:].isdigit():  # STEM.STEP.npz
            p = p.with_suffix("")
    return p.with_name(p.name + ".json")


def save_checkpoint(path: str | Path, learner: ReinforcementLearner, *,
                    extra: Mapping[str, Any] | None = None,
                    extra_arrays: Mapping[str, NDArray[Any]] | None = None) -> Path:
    """Write the learner's whole state (plus the caller's ``extra`` data) atomically.

    ``extra`` must be JSON-able; ``extra_arrays`` are stored in the .npz with an ``x_``
    prefix.  Returns the JSON path (the commit point; see the module docstring).
    """
    json_path = checkpoint_paths(path)
    stem = json_path.with_suffix("")
    arrays = learner.state_arrays()
    for key, value in (extra_arrays or {}).items():
        arrays[f"x_{key}"] = np.asarray(value)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    data = buf.getvalue()
    npz_path = stem.with_name(f"{stem.name}.{learner.t}.npz")
    previous = _previous_npz(json_path)
    atomic_write_bytes(npz_path, data)
    doc = {
        "format": CHECKPOINT_FORMAT,
        "arrays": npz_path.name,
        "arrays_sha256": hashlib.sha256(data).hexdigest(),
        "learner": learner.state_meta(),
        "extra": dict(extra or {}),
    }
    try:
        atomic_write_text(json_path, json.dumps(doc, indent=1) + "\n")
    except BaseException:
        if previous != npz_path:  # the old checkpoint stays valid; drop the orphan arrays
            npz_path.unlink(missing_ok=True)
        raise
    if previous is not None and previous != npz_path:
        previous.unlink(missing_ok=True)
    return json_path


def _previous_npz(json_path: Path) -> Path | None:
    try:
        doc = json.loads(json_path.read_text())
        return json_path.with_name(str(doc["arrays"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def load_checkpoint(path: str | Path) -> tuple[ReinforcementLearner, dict[str, Any],
                                                 dict[str, NDArray[Any]]]:
    """Read a checkpoint: (learner, extra, extra_arrays).  Errors name the file."""
    json_path = checkpoint_paths(path)
    try:
        doc = json.loads(json_path.read_text())
    except FileNotFoundError:
        raise CheckpointError(f"{json_path}: no such checkpoint") from None
    except (OSError, ValueError) as exc:
        raise CheckpointError(f"{json_path}: not a readable checkpoint ({exc})") from None
    if isinstance(doc, dict) and doc.get("format") in _OLD_FORMATS:
        raise CheckpointError(f"{json_path}: written by an older fuzzy_avoid (format "
                              f"{doc['format']}): {_OLD_FORMATS[str(doc['format'])]}")
    if not isinstance(doc, dict) or doc.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{json_path}: not a {CHECKPOINT_FORMAT} file")
    npz_path = json_path.with_name(str(doc.get("arrays", "")))
    try:
        data = npz_path.read_bytes()
    except OSError as exc:
        raise CheckpointError(f"{npz_path}: arrays of checkpoint {json_path.name} "
                              f"unreadable ({exc.strerror or exc})") from None
    if hashlib.sha256(data).hexdigest() != doc.get("arrays_sha256"):
        raise CheckpointError(f"{npz_path}: does not match {json_path.name} (SHA-256 differs)")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except (OSError, ValueError) as exc:
        raise CheckpointError(f"{npz_path}: corrupt arrays ({exc})") from None
    learner = ReinforcementLearner.from_state(doc.get("learner", {}), arrays, str(json_path))
    extra_arrays = {k[2:]: v for k, v in arrays.items() if k.startswith("x_")}
    extra = doc.get("extra", {})
    return learner, dict(extra) if isinstance(extra, dict) else {}, extra_arrays


__all__ = ["CHECKPOINT_FORMAT", "checkpoint_paths", "load_checkpoint", "save_checkpoint"]
