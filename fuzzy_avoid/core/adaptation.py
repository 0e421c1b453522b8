"""The fuzzy controller of §III-B (Table I) that adapts η and α of the GDR every iteration.

Inputs: CE (the change of the normalised steering error E = ȳ2 - ȳ2d between two
iterations) and CCE (the change of CE).  Outputs: Δη and Δα.  Two inputs, two outputs,
25 rules (Table I), min for AND, max aggregation, clipped output sets and centre-of-area
defuzzification, as the paper says.

Fig. 5 -- the membership functions -- is missing from the text, so they are our choice:

* **CE and CCE** (Fig. 5a): five triangular sets NB, NS, ZE, PS, PB with peaks at
  -e, -e/2, 0, e/2, e and half-width e/2 (neighbours cross at 0.5, so the degrees always
  sum to 1); NB and PB are shoulders (1 below -e, above e).  e is in normalised output
  (E = ȳ2 - ȳ2d, the output range ±30° mapped to [0, 1]).
* **The value of e** is chosen from the error changes of a descent, not taken as the
  printed 0.005.  The paper says e "is determined by the convergence criteria" and picks
  0.005 (about 0.3°, three times the 0.1° convergence error).  Read that way, "small"
  is a change of a few tenths of a degree per iteration -- but a healthy descent from the
  Table II start changes the error by several times that per iteration, so Table I's
  NB/PB rows ("big change: decrease η") fire on every early iteration and cut η to its
  floor: the controller brakes exactly the descent heuristic 1 says to speed up.  Chosen:
  :data:`E_DEFAULT` = 0.05, about twice the first change of error on the Fig. 8 pair, so
  that change sits at the peak of NS/PS ("small") and only a change twice as large counts
  as big.  ``fuzzy-avoid experiment fig8`` measures the chosen and the rejected values
  (docs/design.md, "Fig. 5", has what they measured); the on-line consequence is in
  :mod:`fuzzy_avoid.core.supervised` (the rates restart at every pair).
* **Δη and Δα** (Fig. 5b): the same five-triangle shape on [-u, u] (peaks -u, -u/2, 0,
  u/2, u, half-width u/2).  Table I uses only NS, ZE and PS, so the crisp output lies in
  [-u/2, u/2].  Chosen u: ``eta_span`` = 0.2 for Δη and ``alpha_span`` = 0.2 for Δα,
  i.e. one iteration moves η or α by at most ±0.1.  Why: η lives in (0, 1] (the paper's
  range for the learning rate) and the Fig. 8 runs start at 0.05 .. 0.5; a step of up to
  0.1 lets the controller bring any of those starting values to the useful range within
  a few iterations, which is what "not sensitive to the initial value of η and α" asks,
  while one step can never change η by more than 0.1
  (a bounded change keeps the descent stable: the steps of the GDR scale with η).
  fig8 measures u = 0.05 .. 1 beside it (docs/design.md, "Fig. 5").

How Table I is read: rows are CE, columns CCE, each cell "Δη, Δα".  This is the reading
under which the table matches the paper's heuristics: a large |CE| decreases η whatever
CCE is (heuristic 2, rows NB and PB are all NS for Δη), and small CE and CCE increase
both η and α (heuristic 3, the centre cell is PS, PS).

The controller is pure numpy, ROS-free, and does not know the bounds of η and α: the
learner (:mod:`fuzzy_avoid.core.supervised`) adds Δη, Δα and clips.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]

#: The five linguistic values of Fig. 5, in order.
LABELS5 = ("NB", "NS", "ZE", "PS", "PB")

#: Table I: TABLE_I[ce][cce] = (Δη label, Δα label); rows CE, columns CCE (NB .. PB).
TABLE_I: tuple[tuple[tuple[str, str], ...], ...] = (
    (("NS", "NS"), ("NS", "NS"), ("NS", "ZE"), ("NS", "ZE"), ("NS", "ZE")),
    (("NS", "NS"), ("ZE", "ZE"), ("PS", "ZE"), ("ZE", "ZE"), ("NS", "ZE")),
    (("ZE", "ZE"), ("PS", "PS"), ("PS", "PS"), ("PS", "PS"), ("ZE", "ZE")),
    (("NS", "ZE"), ("ZE", "ZE"), ("PS", "ZE"), ("ZE", "ZE"), ("NS", "NS")),
    (("NS", "ZE"), ("NS", "ZE"), ("NS", "ZE"), ("NS", "NS"), ("NS", "NS")),
)

#: The paper's printed e (§V-A): 0.005 in normalised output, about 0.3°.
E_PAPER = 0.005
#: Our e of Fig. 5(a), chosen from the error changes of a descent (module docstring).
E_DEFAULT = 0.05
#: Half-widths u of the Δη and Δα universes (see the module docstring).
ETA_SPAN_DEFAULT = 0.2
ALPHA_SPAN_DEFAULT = 0.2


def five_sets(x: float, e: float) -> FloatArray:
    """Degrees of NB, NS, ZE, PS, PB at ``x`` for the Fig. 5(a) sets on [-e, e]."""
    half = e / 2.0
    peaks = np.array([-e, -half, 0.0, half, e])
    mu = np.clip(1.0 - np.abs(x - peaks) / half, 0.0, 1.0)
    if x <= -e:
        mu[0] = 1.0
    if x >= e:
        mu[4] = 1.0
    return mu


def _output_sets(span: float, points: int) -> tuple[FloatArray, FloatArray]:
    """Grid over [-u, u] and the five output sets sampled on it, shape (5, points)."""
    grid = np.linspace(-span, span, points)
    half = span / 2.0
    peaks = np.array([-span, -half, 0.0, half, span])[:, None]
    return grid, np.clip(1.0 - np.abs(grid[None, :] - peaks) / half, 0.0, 1.0)


def _five_floats(x: float, e: float) -> tuple[float, ...]:
    """:func:`five_sets` on plain floats (the controller runs every iteration)."""
    half = e / 2.0
    out = []
    for peak in (-e, -half, 0.0, half, e):
        v = 1.0 - abs(x - peak) / half
        out.append(v if v > 0.0 else 0.0)
    if x <= -e:
        out[0] = 1.0
    if x >= e:
        out[4] = 1.0
    return tuple(out)


#: Output labels Table I uses, in order: NS, ZE, PS (NB and PB never occur in it).
_USED = (1, 2, 3)


def _rule_codes() -> tuple[tuple[tuple[int, int], ...], ...]:
    return tuple(
        tuple((LABELS5.index(c[0]), LABELS5.index(c[1])) for c in row) for row in TABLE_I
    )


_CODES = _rule_codes()


@dataclass(frozen=True)
class AdaptationController:
    """Table I as a Mamdani controller: ``(CE, CCE) -> (Δη, Δα)``.

    ``e``: half-range of the CE/CCE sets; ``eta_span``, ``alpha_span``: half-ranges u of
    the Δη and Δα universes; ``points``: resolution of the centre-of-area integral, taken
    on a uniform grid over [-u, u] (the aggregated set is piecewise linear; with 401
    points the crisp value is within about 1e-3 u of the exact integral).
    """

    e: float = E_DEFAULT
    eta_span: float = ETA_SPAN_DEFAULT
    alpha_span: float = ALPHA_SPAN_DEFAULT
    points: int = 401
    _grids: FloatArray = field(init=False, repr=False, compare=False)
    _sets: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("e", "eta_span", "alpha_span"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"{name} must be a positive number, got {value}")
        if self.points < 11:
            raise InputError(f"points must be at least 11, got {self.points}")
        eg, es = _output_sets(self.eta_span, self.points)
        ag, as_ = _output_sets(self.alpha_span, self.points)
        # Only the labels Table I uses: (2 outputs, 3 labels, points).
        object.__setattr__(self, "_grids", np.stack([eg, ag]))
        object.__setattr__(self, "_sets", np.stack([es[list(_USED)], as_[list(_USED)]]))

    def label_strengths(self, ce: float, cce: float) -> tuple[FloatArray, FloatArray]:
        """Strength of each output label NB..PB (max over the rules concluding it), (5,) each."""
        s_eta = [0.0] * 5
        s_alpha = [0.0] * 5
        m_ce = _five_floats(ce, self.e)
        m_cce = _five_floats(cce, self.e)
        for r, a in enumerate(m_ce):
            if a <= 0.0:
                continue
            row = _CODES[r]
            for c, b in enumerate(m_cce):
                if b <= 0.0:
                    continue
                w = a if a < b else b
                le, la = row[c]
                if w > s_eta[le]:
                    s_eta[le] = w
                if w > s_alpha[la]:
                    s_alpha[la] = w
        return np.array(s_eta), np.array(s_alpha)

    def infer(self, ce: float, cce: float) -> tuple[float, float]:
        """Crisp (Δη, Δα) by centre of area of the clipped, max-aggregated output sets."""
        if not (math.isfinite(ce) and math.isfinite(cce)):
            raise InputError(f"CE and CCE must be finite, got {ce}, {cce}")
        s_eta, s_alpha = self.label_strengths(ce, cce)
        levels = np.array([s_eta[list(_USED)], s_alpha[list(_USED)]])[:, :, None]
        agg = np.minimum(self._sets, levels).max(axis=1)  # (2, points)
        num = (agg * self._grids).sum(axis=1)
        den = agg.sum(axis=1)
        d_eta = float(num[0] / den[0]) if den[0] > 0.0 else 0.0
        d_alpha = float(num[1] / den[1]) if den[1] > 0.0 else 0.0
        return d_eta, d_alpha


__all__ = [
    "ALPHA_SPAN_DEFAULT",
    "ETA_SPAN_DEFAULT",
    "E_DEFAULT",
    "E_PAPER",
    "LABELS5",
    "TABLE_I",
    "AdaptationController",
    "five_sets",
]
