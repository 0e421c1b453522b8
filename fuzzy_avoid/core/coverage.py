"""Rule coverage: which of the 243 rules a set of training inputs actually exercises.

A supervised learner can only move the steering centre b_2j of a rule that its data fires
(eq. 4: the update of b_2j is proportional to the rule's normalised firing strength).
Rules the data never fires keep whatever they started with -- for the paper's initial
rule base, a steering value that depends only on the rule's number, not on what the robot
sees.  So "how many rules did the demonstrations cover, and which" says where a trained
rule base is learned and where it is still its initial guess; the near field (rules whose
front input d3 is very near) is where that matters most.

A rule j is *covered* by inputs d (N, 5) when at least ``min_pairs`` of them fire it with a
normalised strength mu_j / sum_k mu_k of at least ``threshold`` (default: 0.5, i.e. the rule
dominates the output for that input).  :func:`rule_coverage` returns the counts per rule
and per label of each input; :meth:`RuleCoverage.text` is what ``train-sl`` and
``rulebase show`` print.  Numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import GROUP_COUNT, LABELS, RULE_COUNT
from fuzzy_avoid.core.rulebase import RULE_LABELS, RuleBase, firing_strengths

#: Rows of inputs per block (keeps the (rows, 243) strengths small).
_BLOCK = 8192
#: Names of the five inputs (the groups of eq. 1, left to right).
INPUT_NAMES = ("d1", "d2", "d3", "d4", "d5")


@dataclass(frozen=True)
class RuleCoverage:
    """Coverage of the 243 rules by N inputs (see the module docstring).

    ``hits[j]``: inputs that fire rule j with normalised strength >= ``threshold``;
    ``max_strength[j]``: the largest normalised strength of rule j over the inputs;
    ``total_strength[j]``: the sum of its normalised strengths (how many inputs' worth of
    training it got).
    """

    threshold: float
    min_pairs: int
    inputs: int
    hits: NDArray[np.int64]
    max_strength: NDArray[np.float64]
    total_strength: NDArray[np.float64]

    @property
    def covered(self) -> NDArray[np.bool_]:
        """Which rules are covered (243,)."""
        return np.asarray(self.hits >= self.min_pairs)

    @property
    def count(self) -> int:
        """How many of the 243 rules are covered."""
        return int(self.covered.sum())

    def by_label(self, group: int) -> dict[str, tuple[int, int]]:
        """For input ``group`` (0-based: 2 is d3, the front), label -> (covered, rules)."""
        out = {}
        for code, name in enumerate(LABELS):
            rules = RULE_LABELS[:, group] == code
            out[name] = (int((self.covered & rules).sum()), int(rules.sum()))
        return out

    def summary(self) -> dict[str, Any]:
        """JSON-able figures."""
        return {
            "threshold": self.threshold, "min_pairs": self.min_pairs, "inputs": self.inputs,
            "covered": self.count, "rules": RULE_COUNT,
            "front": {k: {"covered": c, "rules": n} for k, (c, n) in self.by_label(2).items()},
            "uncovered_rules": [int(j) for j in np.flatnonzero(~self.covered)],
        }

    def text(self) -> str:
        """A few lines for the command line."""
        front = self.by_label(2)
        parts = ", ".join(f"{k} {c}/{n}" for k, (c, n) in front.items())
        lines = [
            f"rule coverage: {self.count}/{RULE_COUNT} rules fired with normalised strength "
            f">= {self.threshold:g} by >= {self.min_pairs} of {self.inputs} inputs",
            f"  by the front input d3: {parts}",
        ]
        for g in (0, 1, 3, 4):
            lab = self.by_label(g)
            lines.append(f"  by {INPUT_NAMES[g]}: "
                         + ", ".join(f"{k} {c}/{n}" for k, (c, n) in lab.items()))
        return "\n".join(lines)


def rule_coverage(rule_base: RuleBase, d: ArrayLike, threshold: float = 0.5,
                  min_pairs: int = 1) -> RuleCoverage:
    """Coverage of ``rule_base``'s rules by inputs ``d`` (N, 5) in metres.

    Rows with a non-finite input are left out (a data reader marks unusable groups NaN).
    """
    if not 0.0 < threshold <= 1.0:
        raise ValueError(f"threshold must be in (0, 1], got {threshold}")
    if isinstance(min_pairs, bool) or not isinstance(min_pairs, int) or min_pairs < 1:
        raise ValueError(f"min_pairs must be an integer >= 1, got {min_pairs!r}")
    arr = np.asarray(d, dtype=np.float64).reshape(-1, GROUP_COUNT)
    arr = arr[np.isfinite(arr).all(axis=1)]
    x = np.asarray(rule_base.breakpoints)
    hits = np.zeros(RULE_COUNT, dtype=np.int64)
    peak = np.zeros(RULE_COUNT)
    total = np.zeros(RULE_COUNT)
    for start in range(0, len(arr), _BLOCK):
        mu = firing_strengths(x, np.ascontiguousarray(arr[start:start + _BLOCK]))
        norm = mu.sum(axis=1, keepdims=True)
        w = np.divide(mu, norm, out=np.zeros_like(mu), where=norm > 0)
        hits += (w >= threshold).sum(axis=0)
        peak = np.maximum(peak, w.max(axis=0))
        total += w.sum(axis=0)
    return RuleCoverage(threshold=float(threshold), min_pairs=int(min_pairs),
                        inputs=len(arr), hits=hits, max_strength=peak,
                        total_strength=total)


def unchanged_steering(rule_base: RuleBase, reference: RuleBase,
                       tolerance: float = 1e-9) -> NDArray[np.bool_]:
    """Rules (243,) whose steering centre b_2j is still ``reference``'s (within tolerance,
    rad) -- e.g. against the paper's initial rule base: the rules learning never moved."""
    b = np.asarray(rule_base.steer)
    r = np.asarray(reference.steer)
    return np.asarray(np.abs(b - r) <= tolerance)


__all__ = ["INPUT_NAMES", "RuleCoverage", "rule_coverage", "unchanged_steering"]
