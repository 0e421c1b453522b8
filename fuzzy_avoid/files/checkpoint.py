"""Learner checkpoints: the whole state of a :class:`ReinforcementLearner` in two files.

Checkpoints (:func:`save_checkpoint` / :func:`load_checkpoint`) hold the learner's whole
state -- weights, traces, eligibilities, predictions, the last r^, the RNG state, step and
collision counters, accumulated statistics -- as ``STEM.json`` (parameters, counters, RNG
state, caller's metadata) plus ``STEM.STEP.npz`` (arrays; ``np.savez``, read back with
``allow_pickle=False``).  The .npz is written first under a step-specific name, then the
JSON, which names it and its SHA-256, is renamed into place: the JSON is the commit
point, so a crash at any moment leaves the previous checkpoint or the new one, never a
mixture; what a crash left behind (temporary files, arrays no JSON names) is removed at
the next save.  A resumed learner continues bit for bit as an uninterrupted one would.

Loading trusts nothing: the JSON's size, nesting and fields, the arrays file's name, the
.npz's member sizes (before anything is decompressed), each array's header against its
bytes, and the learner's counters are checked, and every problem is one
:class:`~fuzzy_avoid.errors.CheckpointError` naming the file and the field.
"""

from __future__ import annotations

import glob
import hashlib
import io
import json
import math
import re
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.core.reinforcement import ReinforcementLearner
from fuzzy_avoid.errors import CheckpointError
from fuzzy_avoid.files.atomic import (
    atomic_write_bytes,
    atomic_write_text,
    remove_stale_temporaries,
)

#: Format tag of checkpoint files, bumped on any incompatible change.
CHECKPOINT_FORMAT = "fuzzy_avoid.rl_checkpoint/2"
#: Formats this version refuses with a reason (a resumed run would not continue exactly).
_OLD_FORMATS = {
    "fuzzy_avoid.rl_checkpoint/1": "eq. (17)'s speed base was then the constant b_1, now the "
    "initial rule base's speeds; start the run again from its initial rule base",
}


#: Largest checkpoint JSON read, bytes (parameters, counters and RNG states: kilobytes).
MAX_JSON_BYTES = 16 * 1024 * 1024
#: Largest total size the members of an .npz may declare, as a multiple of the file's size
#: (``np.savez`` stores them uncompressed), plus a mebibyte.
MAX_NPZ_INFLATION = 64
#: Most arrays an .npz may hold.
MAX_ARRAYS = 1000
#: Largest learner step counter accepted (steps are counted one by one).
MAX_STEPS = 2**53
#: Most parallel runs a learner may hold.
MAX_RUNS = 100_000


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
    arrays_of_stem = re.escape(stem.name) + r"\.[0-9]+\.npz"
    remove_stale_temporaries(json_path.parent, arrays_of_stem)  # a save killed before
    orphans = [p for p in json_path.parent.glob(f"{glob.escape(stem.name)}.*.npz")
               if re.fullmatch(arrays_of_stem, p.name) and p not in (previous, npz_path)]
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
    for orphan in orphans:  # arrays of a save killed before its JSON: no JSON names them
        orphan.unlink(missing_ok=True)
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
    doc = _read_json(json_path)
    if isinstance(doc, dict) and doc.get("format") in _OLD_FORMATS:
        raise CheckpointError(f"{json_path}: written by an older fuzzy_avoid (format "
                              f"{doc['format']}): {_OLD_FORMATS[str(doc['format'])]}")
    if not isinstance(doc, dict) or doc.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{json_path}: not a {CHECKPOINT_FORMAT} file")
    name = doc.get("arrays")
    if not isinstance(name, str) or not name or "/" in name or "\\" in name or name in (
            ".", ".."):
        raise CheckpointError(f"{json_path}: arrays: must name a file beside it, got "
                              f"{_short(name)}")
    npz_path = json_path.with_name(name)
    try:
        data = npz_path.read_bytes()
    except OSError as exc:
        raise CheckpointError(f"{npz_path}: arrays of checkpoint {json_path.name} "
                              f"unreadable ({exc.strerror or exc})") from None
    if hashlib.sha256(data).hexdigest() != doc.get("arrays_sha256"):
        raise CheckpointError(f"{npz_path}: does not match {json_path.name} (SHA-256 differs)")
    arrays = _read_npz(data, npz_path)
    meta = doc.get("learner", {})
    _check_learner(meta, json_path)
    learner = ReinforcementLearner.from_state(meta, arrays, str(json_path))
    extra_arrays = {k[2:]: v for k, v in arrays.items() if k.startswith("x_")}
    extra = doc.get("extra", {})
    return learner, dict(extra) if isinstance(extra, dict) else {}, extra_arrays


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _read_json(json_path: Path) -> Any:
    try:
        with json_path.open("rb") as fh:
            raw = fh.read(MAX_JSON_BYTES + 1)
    except FileNotFoundError:
        raise CheckpointError(f"{json_path}: no such checkpoint") from None
    except OSError as exc:
        raise CheckpointError(f"{json_path}: not a readable checkpoint "
                              f"({exc.strerror or exc})") from None
    if len(raw) > MAX_JSON_BYTES:
        raise CheckpointError(f"{json_path}: more than {MAX_JSON_BYTES} bytes, over the limit "
                              "for a checkpoint (MAX_JSON_BYTES)")
    try:
        return json.loads(raw)
    except RecursionError:
        raise CheckpointError(f"{json_path}: not a readable checkpoint (JSON nested too "
                              "deep)") from None
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError
        detail = " ".join(str(exc).split())[:120]
        raise CheckpointError(f"{json_path}: not a readable checkpoint ({detail})") from None


def _read_npz(data: bytes, npz_path: Path) -> dict[str, NDArray[Any]]:
    """The arrays of an .npz, every size checked before anything is read or allocated."""
    where = f"{npz_path}: corrupt arrays"
    arrays: dict[str, NDArray[Any]] = {}
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            infos = zf.infolist()
            if len(infos) > MAX_ARRAYS:
                raise CheckpointError(f"{where} ({len(infos)} members, over the limit of "
                                      f"{MAX_ARRAYS})")
            declared = sum(i.file_size for i in infos)
            if declared > MAX_NPZ_INFLATION * len(data) + (1 << 20):
                raise CheckpointError(
                    f"{where} (its members declare {declared} bytes in a file of "
                    f"{len(data)}: over the limit of {MAX_NPZ_INFLATION}x, MAX_NPZ_INFLATION)")
            for info in infos:
                key = info.filename[:-4] if info.filename.endswith(".npy") else ""
                if not key:
                    raise CheckpointError(f"{where} (member {_short(info.filename)} is not "
                                          "an .npy array)")
                arrays[key] = _read_npy(zf.read(info), f"{where}: array {_short(key)}")
    except CheckpointError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, ValueError, EOFError,
            NotImplementedError, RuntimeError, KeyError, zlib.error) as exc:
        detail = " ".join(str(exc).split())[:120] or type(exc).__name__
        raise CheckpointError(f"{where} ({type(exc).__name__}: {detail})") from None
    return arrays


def _read_npy(raw: bytes, where: str) -> NDArray[Any]:
    """One .npy member, its header checked against the bytes that follow it."""
    fh = io.BytesIO(raw)
    version = np.lib.format.read_magic(fh)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh)
    elif version == (2, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh)
    else:
        raise CheckpointError(f"{where}: .npy format version {version} not read")
    if dtype.hasobject:
        raise CheckpointError(f"{where}: holds Python objects (refused)")
    count = math.prod(shape)
    if count * dtype.itemsize != len(raw) - fh.tell():
        raise CheckpointError(f"{where}: its header says {count * dtype.itemsize} bytes of "
                              f"data, the member holds {len(raw) - fh.tell()}")
    array = np.frombuffer(raw, dtype=dtype, count=count, offset=fh.tell())
    return array.reshape(shape, order="F" if fortran else "C").copy()


def _check_learner(meta: Any, json_path: Path) -> None:
    """The learner's counters, checked before a learner is built from them."""
    if not isinstance(meta, dict):
        raise CheckpointError(f"{json_path}: learner: must be a mapping, got {_short(meta)}")
    for key in ("t", "n", "params", "rng"):
        if key not in meta:
            raise CheckpointError(f"{json_path}: missing field {key!r}")
    for key, low, high in (("t", 0, MAX_STEPS), ("n", 1, MAX_RUNS)):
        value = meta.get(key)
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise CheckpointError(f"{json_path}: learner.{key}: must be a whole number in "
                                  f"[{low}, {high}], got {_short(value)}")
    seed = meta.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)
                             or not 0 <= seed < 2**128):
        raise CheckpointError(f"{json_path}: learner.seed: must be a whole number in "
                              f"[0, 2**128) or null, got {_short(seed)}")
    for key in ("params", "rng"):
        if not isinstance(meta.get(key), dict):
            raise CheckpointError(f"{json_path}: learner.{key}: must be a mapping, got "
                                  f"{_short(meta.get(key))}")


__all__ = ["CHECKPOINT_FORMAT", "checkpoint_paths", "load_checkpoint", "save_checkpoint"]
