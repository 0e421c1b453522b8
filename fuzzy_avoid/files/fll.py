"""Export a rule base to fuzzylite's FLL (FuzzyLite Language), and read such a file back.

The mapping (docs/design.md) makes fuzzylite compute exactly what :meth:`RuleBase.infer` does:

* inputs ``d1`` .. ``d5`` with ``VN`` = ``Ramp x3 x1`` (falls from 1 at x1 to 0 at x3),
  ``NR`` = ``Triangle x2 x4 x6``, ``FR`` = ``Ramp x5 x7`` -- eq. (2); below x1 a decreasing
  Ramp is 1 and above x7 an increasing one is 1, the eq. (2) tails;
* outputs ``speed`` (m/s) and ``steer`` (rad per step) with one ``Constant`` term per rule
  (``r000`` .. ``r242``, the rule's centre b_1j / b_2j), ``defuzzifier: WeightedAverage``
  (height defuzzification, eq. 3) and ``default: 0.0``: where no rule fires, fuzzylite's
  0/0 becomes the default, matching infer's (0, 0);
* one rule per rule j, ``conjunction: AlgebraicProduct`` (Larsen product, eq. 4),
  ``implication: none``, ``activation: General``.

Numbers are written with ``repr`` (shortest exact round trip), so nothing is rounded.  The
input ranges span [0, 2.5] m (beyond d_max = 2.3 m) and every breakpoint, with
``lock-range: false``: fuzzylite does not clamp, and since eq. (2) is constant below an
input's smallest and above its largest breakpoint, a consumer that does clamp to the range
still computes the same.

One caveat, at the nanometre scale: :mod:`fuzzy_avoid.core.rulebase` treats a ramp narrower than
``MIN_WIDTH`` (1 nm) as 1 nm wide, and fuzzylite has no such rule (a Ramp with equal ends is
undefined there).  Such a ramp is exported 1 nm wide about the breakpoint that keeps the
other ramp of its set exact, so outputs can differ only for inputs within 1 nm of it, and
reading the file back yields that widened breakpoint.

The engine ``description`` carries the rule base's provenance as JSON ('#' escaped, since
'#' starts an FLL comment), so :func:`parse_fll` restores it.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_avoid.core.constants import BREAKPOINT_COUNT, GROUP_COUNT, LABELS, RULE_COUNT
from fuzzy_avoid.core.rulebase import MIN_WIDTH, RULE_LABELS, RuleBase, rule_index, rule_label_text
from fuzzy_avoid.errors import FllError, InputError
from fuzzy_avoid.files.atomic import atomic_write_text

#: Names used in the exported engine.
ENGINE_NAME = "fuzzy_avoid"
INPUT_NAMES = tuple(f"d{i + 1}" for i in range(GROUP_COUNT))
OUTPUT_NAMES = ("speed", "steer")
#: Input range written (covers d_max = 2.3 m; widened to the breakpoints if need be).
_INPUT_RANGE = (0.0, 2.5)
#: Output ranges written (widened to the centres if a rule base goes beyond them).
_OUTPUT_RANGES = ((0.0, 0.5), (-math.pi / 3, math.pi / 3))
_PROVENANCE_TAG = "provenance: "


_Fail = Callable[[int, str], FllError]


def term_name(j: int) -> str:
    """The output term of rule ``j``: ``r000`` .. ``r242``."""
    return f"r{j:03d}"


def _num(v: float) -> str:
    return repr(float(v))


def _set_parameters(col: np.ndarray) -> tuple[tuple[float, float], tuple[float, float, float],
                                               tuple[float, float]]:
    """(VN ramp start, end), (NR left, top, right), (FR ramp start, end) for one input."""
    x1, x2, x3, x4, x5, x6, x7 = (float(v) for v in col)
    vn_end = x1 if x3 - x1 >= MIN_WIDTH else x3 - MIN_WIDTH
    nr_left = x2 if x4 - x2 >= MIN_WIDTH else x4 - MIN_WIDTH
    nr_right = x6 if x6 - x4 >= MIN_WIDTH else x4 + MIN_WIDTH
    fr_end = x7 if x7 - x5 >= MIN_WIDTH else x5 + MIN_WIDTH
    return (x3, vn_end), (nr_left, x4, nr_right), (x5, fr_end)


def to_fll(rb: RuleBase, name: str = ENGINE_NAME) -> str:
    """The rule base as FLL text that fuzzylite evaluates to :meth:`RuleBase.infer`."""
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise InputError(f"engine name must be an identifier, got {name!r}")
    x = rb.breakpoints
    provenance = json.dumps(rb.provenance, sort_keys=True, default=_jsonable, allow_nan=False)
    provenance = provenance.replace("#", "\\u0023")
    lines = [
        "# Fuzzy obstacle-avoidance rule base (Ye, Yung & Wang 2003), exported by fuzzy_avoid.",
        "# Inputs d1..d5: group distances in metres; outputs: speed (m/s) and steer (rad per",
        "# step, positive = left). Rule j: labels (l1..l5), j = 81 l1 + 27 l2 + 9 l3 + 3 l4 + l5.",
        f"Engine: {name}",
        f"  description: {_PROVENANCE_TAG}{provenance}",
    ]
    lo = min(_INPUT_RANGE[0], float(x.min()))
    hi = max(_INPUT_RANGE[1], float(x.max()))
    for i, var in enumerate(INPUT_NAMES):
        (vs, ve), (nl, nt, nr), (fs, fe) = _set_parameters(x[:, i])
        lines += [
            f"InputVariable: {var}",
            "  enabled: true",
            f"  range: {_num(lo)} {_num(hi)}",
            "  lock-range: false",
            f"  term: VN Ramp {_num(vs)} {_num(ve)}",
            f"  term: NR Triangle {_num(nl)} {_num(nt)} {_num(nr)}",
            f"  term: FR Ramp {_num(fs)} {_num(fe)}",
        ]
    for var, centres, (rlo, rhi) in zip(OUTPUT_NAMES, (rb.speed, rb.steer), _OUTPUT_RANGES,
                                        strict=True):
        lines += [
            f"OutputVariable: {var}",
            "  enabled: true",
            f"  range: {_num(min(rlo, float(centres.min())))} "
            f"{_num(max(rhi, float(centres.max())))}",
            "  lock-range: false",
            "  aggregation: none",
            "  defuzzifier: WeightedAverage",
            "  default: 0.0",
            "  lock-previous: false",
        ]
        lines += [f"  term: {term_name(j)} Constant {_num(c)}" for j, c in enumerate(centres)]
    lines += [
        "RuleBlock: rules",
        "  enabled: true",
        "  conjunction: AlgebraicProduct",
        "  disjunction: none",
        "  implication: none",
        "  activation: General",
    ]
    for j in range(RULE_COUNT):
        antecedent = " and ".join(
            f"{var} is {LABELS[label]}" for var, label in zip(INPUT_NAMES, RULE_LABELS[j],
                                                              strict=True)
        )
        t = term_name(j)
        lines.append(f"  rule: if {antecedent} then speed is {t} and steer is {t}")
    return "\n".join(lines) + "\n"


def export_fll(rb: RuleBase, path: str | os.PathLike[str], name: str = ENGINE_NAME) -> Path:
    """Write :func:`to_fll` atomically to ``path``."""
    return atomic_write_text(path, to_fll(rb, name))


def _jsonable(obj: Any) -> Any:
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON-serialisable")


# ----------------------------------------------------------------------------- reading back

_RULE_RE = re.compile(
    r"if\s+(?P<ante>.+?)\s+then\s+(?P<cons>.+?)(?:\s+with\s+\S+)?$"
)
_CLAUSE_RE = re.compile(r"(\w+)\s+is\s+(\w+)")


def parse_fll(text: str, source: str = "<fll>") -> RuleBase:
    """Read FLL written by :func:`to_fll` (or by hand in the same shape) into a RuleBase.

    Checks that the text describes this fuzzy system -- five inputs d1..d5 with VN/NR/FR as
    decreasing Ramp / Triangle / increasing Ramp, outputs speed and steer with Constant
    terms, WeightedAverage, AlgebraicProduct, and exactly one rule per label combination
    using all five inputs -- and raises :class:`FllError` naming ``source`` and the line
    otherwise.  This is a reader for this mapping, not a general FLL interpreter.
    """
    sections: list[tuple[str, str, int, list[tuple[int, str, str]]]] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        key, sep, value = line.partition(":")
        if not sep:
            raise FllError(f"{source}: line {lineno}: expected 'key: value', got {line!r}")
        key, value = key.strip(), value.strip()
        if key in ("Engine", "InputVariable", "OutputVariable", "RuleBlock"):
            sections.append((key, value, lineno, []))
        elif not sections:
            raise FllError(f"{source}: line {lineno}: {key!r} before any Engine/variable block")
        else:
            sections[-1][3].append((lineno, key, value))

    def fail(lineno: int, message: str) -> FllError:
        return FllError(f"{source}: line {lineno}: {message}")

    provenance: dict[str, Any] = {}
    x = np.full((BREAKPOINT_COUNT, GROUP_COUNT), np.nan)
    constants: dict[str, dict[str, float]] = {}
    rules: list[tuple[int, str]] = []
    seen_inputs: set[str] = set()
    for kind, name, start, props in sections:
        if kind == "Engine":
            for lineno, key, value in props:
                if key == "description" and value.startswith(_PROVENANCE_TAG):
                    try:
                        loaded = json.loads(value[len(_PROVENANCE_TAG):])
                    except ValueError as exc:
                        raise fail(lineno, f"provenance is not valid JSON: {exc}") from None
                    if isinstance(loaded, dict):
                        provenance = loaded
        elif kind == "InputVariable":
            if name not in INPUT_NAMES:
                raise fail(start, f"unexpected input variable {name!r} (want d1..d5)")
            if name in seen_inputs:
                raise fail(start, f"input variable {name!r} defined twice")
            seen_inputs.add(name)
            _parse_input(name, start, props, x, fail)
        elif kind == "OutputVariable":
            if name not in OUTPUT_NAMES:
                raise fail(start, f"unexpected output variable {name!r} (want speed, steer)")
            if name in constants:
                raise fail(start, f"output variable {name!r} defined twice")
            constants[name] = _parse_output(name, props, fail)
        else:  # RuleBlock
            for lineno, key, value in props:
                if key == "conjunction" and value != "AlgebraicProduct":
                    raise fail(lineno, f"conjunction must be AlgebraicProduct (eq. 4), got "
                                       f"{value!r}")
                if key == "rule":
                    rules.append((lineno, value))
    if not sections or sections[0][0] != "Engine":
        raise FllError(f"{source}: no 'Engine:' block at the start")
    missing = [v for v in INPUT_NAMES if v not in seen_inputs]
    if missing:
        raise FllError(f"{source}: missing input variable(s) {', '.join(missing)}")
    missing = [v for v in OUTPUT_NAMES if v not in constants]
    if missing:
        raise FllError(f"{source}: missing output variable(s) {', '.join(missing)}")

    centres = np.full((RULE_COUNT, 2), np.nan)
    for lineno, text_rule in rules:
        j, outs = _parse_rule(text_rule, lineno, fail)
        if not np.isnan(centres[j]).all():
            raise fail(lineno, f"a second rule for labels {rule_label_text(j)}")
        for o, var in enumerate(OUTPUT_NAMES):
            term = outs.get(var)
            if term is None:
                raise fail(lineno, f"rule does not set {var}")
            if term not in constants[var]:
                raise fail(lineno, f"{var} has no term {term!r}")
            centres[j, o] = constants[var][term]
    absent = np.flatnonzero(np.isnan(centres[:, 0]))
    if absent.size:
        raise FllError(f"{source}: {absent.size} of {RULE_COUNT} rules missing, e.g. "
                       f"{rule_label_text(int(absent[0]))}")
    return RuleBase(breakpoints=x, speed=centres[:, 0], steer=centres[:, 1],
                    provenance=provenance)


def read_fll(path: str | os.PathLike[str]) -> RuleBase:
    """:func:`parse_fll` of a file; errors name the file."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise FllError(f"{path}: cannot read: {exc}") from None
    return parse_fll(text, str(path))


def _floats(value: str, count: int, lineno: int, fail: _Fail) -> list[float]:
    parts = value.split()
    if len(parts) != count:
        raise fail(lineno, f"expected {count} numbers, got {value!r}")
    try:
        out = [float(p) for p in parts]
    except ValueError:
        raise fail(lineno, f"not a number in {value!r}") from None
    if not all(math.isfinite(v) for v in out):
        raise fail(lineno, f"non-finite number in {value!r}")
    return out


def _parse_input(name: str, start: int, props: list[tuple[int, str, str]], x: np.ndarray,
                 fail: _Fail) -> None:
    i = INPUT_NAMES.index(name)
    found: set[str] = set()
    for lineno, key, value in props:
        if key != "term":
            continue
        parts = value.split(None, 2)
        if len(parts) < 3:
            raise fail(lineno, f"term needs 'NAME TYPE PARAMETERS', got {value!r}")
        label, kind, params = parts
        if label in found:
            raise fail(lineno, f"{name}: term {label!r} defined twice")
        found.add(label)
        if label == "VN":
            if kind != "Ramp":
                raise fail(lineno, f"{name}.VN must be a Ramp, got {kind}")
            x3, x1 = _floats(params, 2, lineno, fail)
            if not x1 < x3:
                raise fail(lineno, f"{name}.VN must be a decreasing Ramp (start > end)")
            x[0, i], x[2, i] = x1, x3
        elif label == "NR":
            if kind != "Triangle":
                raise fail(lineno, f"{name}.NR must be a Triangle, got {kind}")
            x2, x4, x6 = _floats(params, 3, lineno, fail)
            if not x2 <= x4 <= x6:
                raise fail(lineno, f"{name}.NR must satisfy left <= top <= right")
            x[1, i], x[3, i], x[5, i] = x2, x4, x6
        elif label == "FR":
            if kind != "Ramp":
                raise fail(lineno, f"{name}.FR must be a Ramp, got {kind}")
            x5, x7 = _floats(params, 2, lineno, fail)
            if not x5 < x7:
                raise fail(lineno, f"{name}.FR must be an increasing Ramp (start < end)")
            x[4, i], x[6, i] = x5, x7
        else:
            raise fail(lineno, f"{name}: unexpected term {label!r} (want VN, NR, FR)")
    missing = [t for t in LABELS if t not in found]
    if missing:
        raise fail(start, f"{name}: missing term(s) {', '.join(missing)}")


def _parse_output(name: str, props: list[tuple[int, str, str]], fail: _Fail) -> dict[str, float]:
    terms: dict[str, float] = {}
    for lineno, key, value in props:
        if key == "defuzzifier" and value.split()[:1] != ["WeightedAverage"]:
            raise fail(lineno, f"{name}: defuzzifier must be WeightedAverage (eq. 3), got "
                               f"{value!r}")
        if key == "term":
            parts = value.split()
            if len(parts) != 3 or parts[1] != "Constant":
                raise fail(lineno, f"{name}: terms must be 'NAME Constant VALUE', got {value!r}")
            if parts[0] in terms:
                raise fail(lineno, f"{name}: term {parts[0]!r} defined twice")
            terms[parts[0]] = _floats(parts[2], 1, lineno, fail)[0]
    return terms


def _parse_rule(text: str, lineno: int, fail: _Fail) -> tuple[int, dict[str, str]]:
    match = _RULE_RE.fullmatch(text.strip())
    if not match:
        raise fail(lineno, f"rule must read 'if ... then ...', got {text!r}")
    clauses = re.split(r"\s+and\s+", match["ante"])
    labels: dict[str, str] = {}
    for clause in clauses:
        m = _CLAUSE_RE.fullmatch(clause.strip())
        if not m:
            raise fail(lineno, f"antecedent clause must be 'dI is LABEL', got {clause!r}")
        var, label = m.groups()
        if var not in INPUT_NAMES or label not in LABELS or var in labels:
            raise fail(lineno, f"bad or repeated antecedent {clause!r}")
        labels[var] = label
    if len(labels) != GROUP_COUNT:
        raise fail(lineno, f"a rule must use all of d1..d5 (joined by 'and'), got {text!r}")
    outs: dict[str, str] = {}
    for clause in re.split(r"\s+and\s+", match["cons"]):
        m = _CLAUSE_RE.fullmatch(clause.strip())
        if not m:
            raise fail(lineno, f"consequent clause must be 'OUTPUT is TERM', got {clause!r}")
        outs[m.group(1)] = m.group(2)
    return rule_index([labels[v] for v in INPUT_NAMES]), outs


__all__ = [
    "ENGINE_NAME",
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "FllError",
    "export_fll",
    "parse_fll",
    "read_fll",
    "term_name",
    "to_fll",
]
