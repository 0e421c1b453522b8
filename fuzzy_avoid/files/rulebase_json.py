"""Rule-base files: versioned, human-readable JSON; the built-in rule bases.

A file looks like this (format ``fuzzy_avoid.rulebase``, version 1; SI units)::

    {
      "format": "fuzzy_avoid.rulebase",
      "version": 1,
      "about": "...",                              (optional, free text)
      "units": {"breakpoints": "m", "speed": "m/s", "steer": "rad"},
      "breakpoints": {"d1": [x1, x2, x3, x4, x5, x6, x7], ..., "d5": [...]},
      "rules": [
        {"j": 0, "labels": "VN VN VN VN VN", "speed": 0.15, "steer": -0.5235987755982988},
        ...                                         (243 rules, j = 81 l1 + ... + l5)
      ],
      "provenance": {...}                           (how it was made: free-form JSON)
    }

Loading validates everything and raises :class:`RuleBaseFileError` naming the file and the
offending field (``rules[17].steer``, ``breakpoints.d3``, ...): format and version, units,
shapes, finiteness, the breakpoint ordering x1 <= x3, x2 <= x4 <= x6, x5 <= x7, bounds
[x_min, x_max], centre bounds (speed in [0, 0.5] m/s, steer in [-pi/3, pi/3] rad: the RL
phase may move a steering centre 30° beyond the supervised ±30°), and that each rule's
labels and ``j`` match its position.  It only parses JSON: nothing is executed or
unpickled.  Saving validates the same way (a file that could not be loaded is never
written) and is atomic (temporary file + rename, :mod:`fuzzy_avoid.files.atomic`).

Built-in names, accepted wherever a rule-base path is: ``paper-initial`` (the paper's
starting point, :func:`fuzzy_avoid.core.rulebase.paper_initial`) and ``default`` (the shipped
``fuzzy_avoid/data/default_rulebase.json``, found with :mod:`importlib.resources` so it
works installed, editable and under colcon).  A built-in name wins over a file of the same
name in the working directory; write ``./default`` to mean the file.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.core.constants import (
    BREAKPOINT_COUNT,
    GROUP_COUNT,
    RULE_COUNT,
    SPEED_BOUNDS,
    STEER_BOUNDS,
    X_MAX,
    X_MIN,
)
from fuzzy_avoid.core.rulebase import RuleBase, paper_initial, rule_label_text
from fuzzy_avoid.errors import FuzzyAvoidError, RuleBaseFileError
from fuzzy_avoid.files.atomic import atomic_write_text, not_regular

FORMAT_NAME = "fuzzy_avoid.rulebase"
FORMAT_VERSION = 1
UNITS = {"breakpoints": "m", "speed": "m/s", "steer": "rad"}
INPUT_KEYS = tuple(f"d{i + 1}" for i in range(GROUP_COUNT))
#: Bounds are checked with this slack (1 nm, 1 nrad, 1 nm/s) so that a value computed as
#: exactly a bound (e.g. 2 x 30° in floating point) is not refused for rounding.
BOUND_SLACK = 1e-9
#: Larger files are refused unread (a rule-base file is ~30 kB).
MAX_FILE_BYTES = 16 * 1024 * 1024

BUILTIN_NAMES = ("paper-initial", "default")
_DEFAULT_RESOURCE = ("fuzzy_avoid", "data/default_rulebase.json")
_ABOUT = (
    "Fuzzy obstacle-avoidance rule base (Ye, Yung & Wang 2003, eqs. 2-4). breakpoints: per "
    "input d1..d5 (group distances), x1..x7 of eq. (2): VN falls from x1 to x3, NR rises "
    "x2..x4 and falls x4..x6, FR rises x5..x7. rules[j]: labels l1..l5 with "
    "j = 81 l1 + 27 l2 + 9 l3 + 3 l4 + l5 (VN=0, NR=1, FR=2); speed = b_1j, steer = b_2j "
    "(steering per 0.3 s step, positive = left)."
)
_KEYS_REQUIRED = ("format", "version", "units", "breakpoints", "rules", "provenance")
_KEYS_OPTIONAL = ("about",)


# ----------------------------------------------------------------------------- writing


def rulebase_to_dict(rb: RuleBase) -> dict[str, Any]:
    """The file's JSON object for ``rb`` (not validated; see :func:`check_rulebase`)."""
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "about": _ABOUT,
        "units": dict(UNITS),
        "breakpoints": {
            key: [float(v) for v in rb.breakpoints[:, i]] for i, key in enumerate(INPUT_KEYS)
        },
        "rules": [
            {"j": j, "labels": rule_label_text(j), "speed": float(rb.speed[j]),
             "steer": float(rb.steer[j])}
            for j in range(RULE_COUNT)
        ],
        "provenance": rb.provenance,
    }


def dumps_rulebase(rb: RuleBase, source: str = "<rule base>") -> str:
    """The rule-base file text: validated, one rule per line, floats at full precision."""
    check_rulebase(rb, source)
    data = rulebase_to_dict(rb)
    try:
        provenance = json.dumps(data["provenance"], indent=2, sort_keys=True,
                                allow_nan=False, default=_jsonable)
    except (TypeError, ValueError) as exc:
        raise RuleBaseFileError(source, "provenance", f"not valid JSON: {exc}") from None
    dump = json.dumps
    lines = ["{"]
    for key in ("format", "version", "about", "units"):
        lines.append(f"  {dump(key)}: {dump(data[key])},")
    lines.append('  "breakpoints": {')
    items = list(data["breakpoints"].items())
    for k, (key, col) in enumerate(items):
        lines.append(f"    {dump(key)}: {dump(col)}" + ("," if k < len(items) - 1 else ""))
    lines.append("  },")
    lines.append('  "rules": [')
    for j, rule in enumerate(data["rules"]):
        lines.append(f"    {dump(rule)}" + ("," if j < RULE_COUNT - 1 else ""))
    lines.append("  ],")
    lines.append('  "provenance": ' + provenance.replace("\n", "\n  "))
    lines.append("}")
    return "\n".join(lines) + "\n"


def save_rulebase(rb: RuleBase, path: str | os.PathLike[str]) -> Path:
    """Validate ``rb`` and write it to ``path`` atomically (never a half-written file).

    Raises :class:`RuleBaseFileError` (naming ``path`` and the field) for a rule base that
    :func:`load_rulebase` would refuse, e.g. a centre outside its bounds: clip first.
    """
    text = dumps_rulebase(rb, str(path))
    return atomic_write_text(path, text)


def check_rulebase(rb: RuleBase, source: str = "<rule base>") -> None:
    """Raise :class:`RuleBaseFileError` if ``rb`` breaks a rule a file must follow."""
    for i, key in enumerate(INPUT_KEYS):
        _check_breakpoint_column(rb.breakpoints[:, i].tolist(), source, f"breakpoints.{key}")
    for j in range(RULE_COUNT):
        _check_centre(float(rb.speed[j]), SPEED_BOUNDS, source, f"rules[{j}].speed")
        _check_centre(float(rb.steer[j]), STEER_BOUNDS, source, f"rules[{j}].steer")
    if not isinstance(rb.provenance, Mapping):
        raise RuleBaseFileError(source, "provenance", "must be a JSON object (a dict)")


def _jsonable(obj: Any) -> Any:
    if hasattr(obj, "tolist"):  # numpy scalars and arrays
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON-serialisable")


# ----------------------------------------------------------------------------- reading


def load_rulebase(source: str | os.PathLike[str]) -> RuleBase:
    """A rule base from a file path or a built-in name (``paper-initial``, ``default``).

    A ``str`` equal to a built-in name means the built-in; any other string, and any
    ``Path``, is a file.  Raises :class:`RuleBaseFileError` (a ``ValueError``) naming the
    file and the field for anything unreadable or invalid.
    """
    if isinstance(source, str) and source in BUILTIN_NAMES:
        if source == "paper-initial":
            return paper_initial()
        return _load_default()
    path = Path(source).expanduser()
    problem = not_regular(path)
    if problem:
        raise RuleBaseFileError(str(path), None, problem.replace("a regular file",
                                                                 "a rule-base file"))
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except IsADirectoryError:
        raise RuleBaseFileError(str(path), None, "is a directory, not a rule-base file") from None
    except FileNotFoundError:
        hint = f" (built-in names: {', '.join(BUILTIN_NAMES)})" if not path.suffix else ""
        raise RuleBaseFileError(str(path), None, f"no such file{hint}") from None
    except OSError as exc:
        raise RuleBaseFileError(str(path), None, f"cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise RuleBaseFileError(str(path), None,
                                f"larger than {MAX_FILE_BYTES} bytes: not a rule-base file")
    return loads_rulebase(raw, str(path))


def default_rulebase_resource() -> Any:
    """The shipped default rule-base file as an importlib.resources Traversable."""
    package, name = _DEFAULT_RESOURCE
    return resources.files(package).joinpath(name)


def _load_default() -> RuleBase:
    res = default_rulebase_resource()
    label = f"default ({res})"
    try:
        raw = res.read_bytes()
    except OSError as exc:
        raise RuleBaseFileError(label, None, f"the shipped default rule base cannot be read: "
                                f"{exc.strerror or exc} (is the package installed with "
                                f"its data files?)") from None
    return loads_rulebase(raw, label)


def loads_rulebase(text: str | bytes, source: str = "<string>") -> RuleBase:
    """Parse and validate rule-base file text; errors name ``source`` and the field."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise RuleBaseFileError(source, None, f"not UTF-8 text ({exc.reason} at byte "
                                    f"{exc.start})") from None
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_constant,
                          parse_int=_integer)
    except _DuplicateKeyError as exc:
        raise RuleBaseFileError(source, None, f"duplicate key {exc.key!r} in a JSON object") \
            from None
    except json.JSONDecodeError as exc:
        raise RuleBaseFileError(source, None, f"not valid JSON: {exc.msg} at line {exc.lineno} "
                                f"column {exc.colno}") from None
    except RecursionError:
        raise RuleBaseFileError(source, None, "not valid JSON: nested too deeply") from None
    return rulebase_from_dict(data, source)


def rulebase_from_dict(data: Any, source: str = "<data>") -> RuleBase:
    """Validate a parsed rule-base file object and build the RuleBase."""

    def fail(field: str | None, problem: str) -> RuleBaseFileError:
        return RuleBaseFileError(source, field, problem)

    if not isinstance(data, dict):
        raise fail(None, f"must hold a JSON object, got {_kind(data)}")
    fmt = data.get("format")
    if fmt != FORMAT_NAME:
        raise fail("format", f"must be {FORMAT_NAME!r}, got {fmt!r}: not a rule-base file")
    version = data.get("version")
    if not isinstance(version, int) or isinstance(version, bool):
        raise fail("version", f"must be an integer, got {version!r}")
    if version > FORMAT_VERSION:
        raise fail("version", f"{version} is newer than this fuzzy_avoid reads "
                   f"({FORMAT_VERSION}): upgrade fuzzy_avoid")
    if version < 1:
        raise fail("version", f"{version} is not a valid version (1 is the first)")
    for key in _KEYS_REQUIRED:
        if key not in data:
            raise fail(key, "missing")
    unknown = sorted(set(data) - set(_KEYS_REQUIRED) - set(_KEYS_OPTIONAL))
    if unknown:
        raise fail(unknown[0], "unknown key (put extra information in provenance)")
    if "about" in data and not isinstance(data["about"], str):
        raise fail("about", f"must be a string, got {_kind(data['about'])}")

    units = data["units"]
    if not isinstance(units, dict):
        raise fail("units", f"must be an object, got {_kind(units)}")
    for key, unit in UNITS.items():
        if units.get(key) != unit:
            raise fail(f"units.{key}", f"must be {unit!r} (SI), got {units.get(key)!r}")
    extra = sorted(set(units) - set(UNITS))
    if extra:
        raise fail(f"units.{extra[0]}", "unknown key")

    bps = data["breakpoints"]
    if not isinstance(bps, dict):
        raise fail("breakpoints", f"must be an object with keys d1..d5, got {_kind(bps)}")
    extra = sorted(set(bps) - set(INPUT_KEYS))
    if extra:
        raise fail(f"breakpoints.{extra[0]}", "unknown input (want d1..d5)")
    x = np.empty((BREAKPOINT_COUNT, GROUP_COUNT))
    for i, key in enumerate(INPUT_KEYS):
        field = f"breakpoints.{key}"
        if key not in bps:
            raise fail(field, "missing")
        col = bps[key]
        if not isinstance(col, list) or len(col) != BREAKPOINT_COUNT:
            raise fail(field, f"must be a list of {BREAKPOINT_COUNT} numbers x1..x7, got "
                       f"{_kind(col)}")
        values = [_number(v, source, f"{field}[{r}] (x{r + 1})") for r, v in enumerate(col)]
        _check_breakpoint_column(values, source, field)
        x[:, i] = values

    rules = data["rules"]
    if not isinstance(rules, list) or len(rules) != RULE_COUNT:
        raise fail("rules", f"must be a list of {RULE_COUNT} rules, got {_kind(rules)}")
    speed = np.empty(RULE_COUNT)
    steer = np.empty(RULE_COUNT)
    for j, rule in enumerate(rules):
        field = f"rules[{j}]"
        if not isinstance(rule, dict):
            raise fail(field, f"must be an object, got {_kind(rule)}")
        for key in ("j", "labels", "speed", "steer"):
            if key not in rule:
                raise fail(f"{field}.{key}", "missing")
        extra = sorted(set(rule) - {"j", "labels", "speed", "steer"})
        if extra:
            raise fail(f"{field}.{extra[0]}", "unknown key")
        if not isinstance(rule["j"], int) or isinstance(rule["j"], bool) or rule["j"] != j:
            raise fail(f"{field}.j", f"is {rule['j']!r} at position {j}: rules must be in "
                       f"order j = 0..{RULE_COUNT - 1}")
        expected = rule_label_text(j)
        labels = rule["labels"]
        if not isinstance(labels, str) or labels.split() != expected.split():
            raise fail(f"{field}.labels", f"is {labels!r}, but rule {j} is {expected!r} "
                       f"(j = 81 l1 + 27 l2 + 9 l3 + 3 l4 + l5)")
        speed[j] = _number(rule["speed"], source, f"{field}.speed")
        steer[j] = _number(rule["steer"], source, f"{field}.steer")
        _check_centre(speed[j], SPEED_BOUNDS, source, f"{field}.speed")
        _check_centre(steer[j], STEER_BOUNDS, source, f"{field}.steer")

    provenance = data["provenance"]
    if not isinstance(provenance, dict):
        raise fail("provenance", f"must be an object, got {_kind(provenance)}")
    return RuleBase(breakpoints=x, speed=speed, steer=steer, provenance=provenance)


# ----------------------------------------------------------------------------- checks


def _check_breakpoint_column(values: list[float], source: str, field: str) -> None:
    for r, v in enumerate(values):
        name = f"{field}[{r}] (x{r + 1})"
        if not math.isfinite(v):
            raise RuleBaseFileError(source, name, f"is {v}: must be finite")
        if not X_MIN - BOUND_SLACK <= v <= X_MAX + BOUND_SLACK:
            raise RuleBaseFileError(source, name, f"is {v} m, outside [x_min, x_max] = "
                                    f"[{X_MIN}, {X_MAX}] m")
    x1, x2, x3, x4, x5, x6, x7 = values
    for (a, b), (na, nb), set_name in (
        ((x1, x3), ("x1", "x3"), "VN"),
        ((x2, x4), ("x2", "x4"), "NR"),
        ((x4, x6), ("x4", "x6"), "NR"),
        ((x5, x7), ("x5", "x7"), "FR"),
    ):
        if not a <= b:
            raise RuleBaseFileError(source, field, f"{set_name} needs {na} <= {nb}, got "
                                    f"{na} = {a} > {nb} = {b}")


def _check_centre(v: float, bounds: tuple[float, float], source: str, field: str) -> None:
    if not math.isfinite(v):
        raise RuleBaseFileError(source, field, f"is {v}: must be finite")
    lo, hi = bounds
    if not lo - BOUND_SLACK <= v <= hi + BOUND_SLACK:
        raise RuleBaseFileError(source, field, f"is {v}, outside [{lo:.6g}, {hi:.6g}]")


def _number(v: Any, source: str, field: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise RuleBaseFileError(source, field, f"must be a number, got {_kind(v)}")
    try:
        out = float(v)
    except OverflowError:
        raise RuleBaseFileError(source, field, "is too large to be a float") from None
    if not math.isfinite(out):
        raise RuleBaseFileError(source, field, f"is {out}: must be finite")
    return out


def _kind(v: Any) -> str:
    if isinstance(v, list):
        return f"a list of {len(v)}"
    if isinstance(v, dict):
        return "an object"
    if v is None:
        return "null"
    return f"{type(v).__name__} {v!r}"[:80]


class _DuplicateKeyError(FuzzyAvoidError):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKeyError(key)
        out[key] = value
    return out


def _integer(digits: str) -> int | float:
    """JSON integers; one too long to be a rule-base value becomes a float (inf beyond the
    float range), so the field check names the field instead of Python's digit limit."""
    return int(digits) if len(digits.lstrip("-")) <= 30 else float(digits)


def _constant(name: str) -> float:
    """NaN / Infinity literals parse (JSON extensions) so the check can name the field."""
    return float(name.replace("Infinity", "inf"))


__all__ = [
    "BUILTIN_NAMES",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "SPEED_BOUNDS",
    "STEER_BOUNDS",
    "RuleBaseFileError",
    "check_rulebase",
    "default_rulebase_resource",
    "dumps_rulebase",
    "load_rulebase",
    "loads_rulebase",
    "rulebase_from_dict",
    "rulebase_to_dict",
    "save_rulebase",
]
