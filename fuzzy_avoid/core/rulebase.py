"""The paper's neural fuzzy system (§II-C, eqs. 2-4): 5 inputs x {VN, NR, FR}, 243 rules.

Conventions (fixed by docs/design.md, relied on by every other module):

* breakpoints ``X`` have shape (7, 5): ``X[r-1, i-1]`` is x_ri in metres, ordered
  x1 <= x3 (VN), x2 <= x4 <= x6 (NR), x5 <= x7 (FR), all in [x_min, x_max];
* rule j (0-based) has labels (l1..l5) with j = 81 l1 + 27 l2 + 9 l3 + 3 l4 + l5,
  VN = 0, NR = 1, FR = 2 -- i.e. C order over a (3, 3, 3, 3, 3) tensor;
* centres ``B`` have shape (243, 2): column 0 the speed centres b_1j (m/s), column 1 the
  steering centres b_2j (rad per step).

Inference is Larsen product + height defuzzification (eqs. 3-4).  Because the firing
strengths are the outer product of five 3-vectors, sum_j mu_j factorises into the product
of the five per-input sums, and sums over rules are tensor contractions: nothing here
loops over the 243 rules.

When no rule fires (possible only for learned breakpoints that leave a gap between two
sets of one input) the output is defined as (0, 0) -- stop, go straight -- and all
gradients are zero there; :func:`coverage_gaps` reports such gaps.

The functions on raw arrays -- :mod:`fuzzy_avoid.core.inference` (``memberships``,
``firing_strengths``, ``infer_raw``) and :mod:`fuzzy_avoid.core.gradients`
(``gradients_raw``, ``gradients_one``), re-exported here -- are what the learners call in
their inner loops; :class:`RuleBase` wraps them with validation and metadata.  For ONE
input, call ``gradients_one(x, b, d)`` rather than building a RuleBase per step.  File I/O
lives in :mod:`fuzzy_avoid.files.rulebase_json`, FLL export in :mod:`fuzzy_avoid.files.fll`,
pictures in :mod:`fuzzy_avoid.plots.rulebase`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import (
    BREAKPOINT_COUNT,
    GROUP_COUNT,
    RULE_COUNT,
    SUPERVISED_SPEED,
    X_MAX,
    X_MIN,
    Y2_MAX,
    Y2_MIN,
)
from fuzzy_avoid.core.gradients import Gradients, gradients_one, gradients_raw
from fuzzy_avoid.core.inference import (
    MIN_WIDTH,
    RULE_LABELS,
    ScalarInputs,
    _ScalarModel,
    firing_strengths,
    infer_raw,
    memberships,
    rule_index,
    rule_label_text,
    scalar_memberships,
)
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]

#: Table II initial breakpoints (cm): x1 = x2 = 40, x3 = x4 = x5 = 120, x6 = x7 = 200.
PAPER_INITIAL_BREAKPOINTS_CM = (40.0, 40.0, 120.0, 120.0, 120.0, 200.0, 200.0)

def check_inputs(d: ArrayLike) -> tuple[FloatArray, bool]:
    """Validate inputs for inference: returns (d as (N, 5) float array, was_single).

    NaN and +/-inf are refused with an error naming the input (d1..d5) and, for a batch,
    the row: turning REP 117 readings into distances is the sensing layer's job.
    """
    arr = np.asarray(d, dtype=np.float64)
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != GROUP_COUNT:
        raise InputError(
            f"inputs must have shape ({GROUP_COUNT},) or (N, {GROUP_COUNT}), got "
            f"{np.asarray(d).shape}"
        )
    if not np.isfinite(arr).all():
        row, col = np.argwhere(~np.isfinite(arr))[0]
        where = f"input d{col + 1}" + ("" if single else f" of row {row}")
        raise InputError(f"{where} is {arr[row, col]}: inputs must be finite distances in metres")
    return arr, single


def coverage_gaps(x: ArrayLike) -> list[str]:
    """Describe distance intervals where one input has no set with positive membership."""
    xa = np.asarray(x, dtype=np.float64)
    gaps = []
    for i in range(GROUP_COUNT):
        _, x2, x3, _, x5, x6, _ = xa[:, i]
        if x3 <= x2:
            gaps.append(f"d{i + 1}: no set fires on [{x3:.4g}, {x2:.4g}] m (VN ends before NR)")
        if x6 <= x5:
            gaps.append(f"d{i + 1}: no set fires on [{x6:.4g}, {x5:.4g}] m (NR ends before FR)")
    return gaps


def paper_initial_breakpoints() -> FloatArray:
    """Table II breakpoints in metres, the same for all five inputs, shape (7, 5)."""
    col = np.array(PAPER_INITIAL_BREAKPOINTS_CM) / 100.0
    return np.repeat(col[:, None], GROUP_COUNT, axis=1)


def paper_initial_steering() -> FloatArray:
    """b_2j "covering (y2_min, y2_max) evenly" (§V-A): 243 evenly spaced values.

    Our reading: b_2j = y2_min + j (y2_max - y2_min) / 242 in rule order j = 0..242, so
    rule 0 (all VN) starts at -30° and rule 242 (all FR) at +30°.  The paper does not say
    how the centres are assigned to rules; any assignment is only a starting point that
    the supervised phase overwrites.
    """
    return np.linspace(Y2_MIN, Y2_MAX, RULE_COUNT)


def _frozen(a: ArrayLike, shape: tuple[int, ...], name: str) -> FloatArray:
    arr = np.array(a, dtype=np.float64)
    if arr.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class RuleBase:
    """A complete rule base: breakpoints (7, 5) m, speed and steering centres (243,) each.

    Immutable: learners build new instances with :meth:`replace`.  ``provenance`` is free-
    form JSON-able metadata saying how the rule base was made.
    """

    breakpoints: FloatArray
    speed: FloatArray
    steer: FloatArray
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "breakpoints", _frozen(self.breakpoints, (BREAKPOINT_COUNT, GROUP_COUNT),
                                         "breakpoints")
        )
        object.__setattr__(self, "speed", _frozen(self.speed, (RULE_COUNT,), "speed"))
        object.__setattr__(self, "steer", _frozen(self.steer, (RULE_COUNT,), "steer"))
        centres = np.stack([self.speed, self.steer], axis=1)
        centres.setflags(write=False)
        object.__setattr__(self, "_centres", centres)
        object.__setattr__(self, "_scalar", _ScalarModel(self.breakpoints, centres))

    @property
    def centres(self) -> FloatArray:
        """Speed and steering centres as one (243, 2) array (read-only)."""
        return self._centres  # type: ignore[attr-defined]

    def replace(self, **changes: Any) -> RuleBase:
        """A copy with some of breakpoints/speed/steer/provenance replaced."""
        values: dict[str, Any] = {
            "breakpoints": self.breakpoints,
            "speed": self.speed,
            "steer": self.steer,
            "provenance": dict(self.provenance),
        }
        values.update(changes)
        return RuleBase(**values)

    def infer(self, d: ArrayLike) -> FloatArray:
        """Outputs (speed m/s, steer rad) for d (5,) -> (2,) or (N, 5) -> (N, 2), metres."""
        if isinstance(d, (list, tuple, np.ndarray)) and np.ndim(d) == 1 and len(d) == GROUP_COUNT:
            values = d.tolist() if isinstance(d, np.ndarray) else [float(v) for v in d]
            if all(math.isfinite(v) for v in values):
                return self._scalar.infer(values)  # type: ignore[attr-defined]
        arr, single = check_inputs(d)
        y = infer_raw(self.breakpoints, self.centres, arr)
        return y[0] if single else y

    def firing_strengths(self, d: ArrayLike) -> FloatArray:
        """mu_j of eq. (4): (243,) for one input, (N, 243) for a batch."""
        arr, single = check_inputs(d)
        w = firing_strengths(self.breakpoints, arr)
        return w[0] if single else w

    def memberships(self, d: ArrayLike) -> FloatArray:
        """Membership degrees (5, 3) or (N, 5, 3): per input, VN, NR, FR."""
        arr, single = check_inputs(d)
        m = memberships(self.breakpoints, arr)
        return m[0] if single else m

    def gradients(self, d: ArrayLike) -> Gradients:
        """Analytic gradients; always batched arrays (N >= 1), even for one input (5,).

        One input goes through the fast :func:`gradients_one` path.
        """
        arr, _ = check_inputs(d)
        return gradients_raw(self.breakpoints, self.centres, arr)


def paper_initial() -> RuleBase:
    """The paper's starting point: Table II breakpoints, b_1j = 0.15 m/s, even b_2j."""
    return RuleBase(
        breakpoints=paper_initial_breakpoints(),
        speed=np.full(RULE_COUNT, SUPERVISED_SPEED),
        steer=paper_initial_steering(),
        provenance={
            "made_by": "fuzzy_avoid.core.rulebase.paper_initial",
            "description": "Table II breakpoints; b_1j = 0.15 m/s; b_2j evenly over "
            "[-0.5236, 0.5236] rad in rule order",
        },
    )


__all__ = [
    "MIN_WIDTH",
    "RULE_LABELS",
    "X_MAX",
    "X_MIN",
    "Gradients",
    "RuleBase",
    "ScalarInputs",
    "check_inputs",
    "coverage_gaps",
    "firing_strengths",
    "gradients_one",
    "gradients_raw",
    "infer_raw",
    "memberships",
    "paper_initial",
    "paper_initial_breakpoints",
    "paper_initial_steering",
    "rule_index",
    "rule_label_text",
    "scalar_memberships",
]
