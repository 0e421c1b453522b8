"""What learning changed in a rule base, rule by rule: ``fuzzy-avoid rulebase diff A B``.

Two rule bases over the same 243 rules (rule j has the same labels in both) differ in their
speed and steering centres, and possibly in their breakpoints.  :func:`rule_diff` gives
each rule's change (B minus A) and, given how often each rule fires where the robot drives
(*usage*: the share of decisions a rule's normalised firing strength accounts for, e.g.
measured in held-out worlds), which of the changes matter.

Directions are read from a rule's labels.  A group's *closeness* is 1 for VN, 1/2 for NR
and 0 for FR; a rule's *side* is the sign of (closeness of the right groups d4, d5) minus
(closeness of the left groups d1, d2).  A steering change toward the positive (left) side
when the right is nearer is a turn *away* from the nearer side: ``away`` = side x delta
steer, positive when the change turns the robot further away from what is near.  The
front group d3's label splits the speed changes (does learning slow down where the front
is very near?).  Numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.core.constants import LABELS, RULE_COUNT
from fuzzy_avoid.core.rulebase import RULE_LABELS, RuleBase

#: Closeness of a label: VN, NR, FR.
CLOSENESS = np.array([1.0, 0.5, 0.0])
#: Default thresholds for "moved": 5 mm/s of speed, half a degree of steering per step.
SPEED_TOL = 0.005
STEER_TOL = math.radians(0.5)


def rule_sides() -> NDArray[np.float64]:
    """Each rule's side (243,): +1 right nearer, -1 left nearer, 0 balanced."""
    c = CLOSENESS[np.asarray(RULE_LABELS)]
    return np.sign((c[:, 3] + c[:, 4]) - (c[:, 0] + c[:, 1]))


@dataclass(frozen=True)
class RuleDiff:
    """Per-rule changes from A to B (see the module docstring); arrays of shape (243,)."""

    d_speed: NDArray[np.float64]
    d_steer: NDArray[np.float64]
    breakpoint_shift: float  # largest |x_B - x_A| over the 35 breakpoints (m)
    usage: NDArray[np.float64] | None = None

    def moved(self, speed_tol: float = SPEED_TOL,
              steer_tol: float = STEER_TOL) -> NDArray[np.bool_]:
        """Rules whose speed or steering centre moved by more than the tolerances."""
        return np.asarray((np.abs(self.d_speed) > speed_tol) |
                          (np.abs(self.d_steer) > steer_tol))

    def summary(self) -> dict[str, Any]:
        """Counts and mean changes, overall, by the front label, and usage-weighted."""
        labels = np.asarray(RULE_LABELS)
        away = rule_sides() * self.d_steer
        out: dict[str, Any] = {
            "rules_moved": int(self.moved().sum()),
            "speed_moved": int((np.abs(self.d_speed) > SPEED_TOL).sum()),
            "steer_moved": int((np.abs(self.d_steer) > STEER_TOL).sum()),
            "mean_d_speed": float(self.d_speed.mean()),
            "mean_abs_d_steer_deg": float(np.degrees(np.abs(self.d_steer)).mean()),
            "mean_away_deg": float(np.degrees(away[rule_sides() != 0]).mean()),
            "breakpoint_shift_m": self.breakpoint_shift,
            "by_front": {LABELS[k]: {
                "rules": int((labels[:, 2] == k).sum()),
                "mean_d_speed": float(self.d_speed[labels[:, 2] == k].mean()),
                "mean_away_deg": float(np.degrees(
                    away[(labels[:, 2] == k) & (rule_sides() != 0)]).mean()),
            } for k in range(3)},
        }
        if self.usage is not None:
            u = self.usage / max(float(self.usage.sum()), 1e-300)
            out["usage_weighted"] = {
                "mean_d_speed": float((u * self.d_speed).sum()),
                "mean_abs_d_steer_deg": float((u * np.degrees(np.abs(self.d_steer))).sum()),
                "mean_away_deg": float((u * np.degrees(away)).sum()),
                "share_of_use_in_moved_rules": float(u[self.moved()].sum()),
            }
        return out

    def ranked(self, top: int = 20) -> list[dict[str, Any]]:
        """The ``top`` moved rules: the most used first (without usage: the largest
        changes first, speed in units of 5 mm/s and steering in half degrees)."""
        moved = np.flatnonzero(self.moved())
        size = np.abs(self.d_speed[moved]) / SPEED_TOL + np.abs(self.d_steer[moved]) / STEER_TOL
        key = size if self.usage is None else self.usage[moved]
        order = moved[np.argsort(-key, kind="stable")][:top]
        sides = rule_sides()
        return [{"rule": int(j),
                 "labels": " ".join(LABELS[k] for k in RULE_LABELS[j]),
                 "d_speed": float(self.d_speed[j]),
                 "d_steer_deg": float(np.degrees(self.d_steer[j])),
                 "away_deg": float(np.degrees(sides[j] * self.d_steer[j])),
                 "usage": None if self.usage is None else float(self.usage[j])}
                for j in order]


def rule_diff(a: RuleBase, b: RuleBase, usage: NDArray[np.float64] | None = None) -> RuleDiff:
    """The change from ``a`` to ``b``; ``usage`` (243,) says how often each rule fires."""
    if usage is not None and np.shape(usage) != (RULE_COUNT,):
        raise ValueError(f"usage must have {RULE_COUNT} entries, got {np.shape(usage)}")
    shift = float(np.abs(np.asarray(b.breakpoints) - np.asarray(a.breakpoints)).max())
    return RuleDiff(d_speed=np.asarray(b.speed) - np.asarray(a.speed),
                    d_steer=np.asarray(b.steer) - np.asarray(a.steer),
                    breakpoint_shift=shift,
                    usage=None if usage is None else np.asarray(usage, dtype=np.float64))


__all__ = ["CLOSENESS", "RuleDiff", "rule_diff", "rule_sides"]
