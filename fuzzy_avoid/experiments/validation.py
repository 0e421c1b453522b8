"""Scoring a rule base alone on held-out worlds: what training validates against.

:func:`score_alone` drives a rule base without a goal, unguarded (raw readings, no sonar
filter, no safety layer: the rule base alone), from random collision-free starts in
generated worlds of one split (:mod:`sim_node.worldgen`), exactly as ``experiment
generalize`` measures its ``paper`` guard, and returns the collision-free rate and the mean
speed.  :func:`tune_validator` fixes the worlds, starts and noise seeds so that every call
scores on the same runs: the function shared training keeps its best rule base by
(:mod:`fuzzy_avoid.training.shared`).  Validation uses the ``tune`` split only, never
``report``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.safety import GUARD_OFF
from fuzzy_avoid.experiments.evaluation import FuzzyController, run_navigation
from sim_node.worldgen import generate_world, split_seeds

#: Clearance (m, centre to obstacle) of the random starts: that of ``experiment generalize``.
START_CLEARANCE = 0.30


def score_alone(rb: RuleBase, seeds: Sequence[int], *, starts: int, steps: int,
                noise: Sequence[float] = (0.0,), seed: int = 0,
                guard: Any = GUARD_OFF) -> dict[str, float]:
    """Collision-free rate and mean speed of ``rb`` alone over ``seeds`` x ``starts`` x
    ``noise`` runs of ``steps`` steps, no goal (see the module docstring).  With a
    ``guard`` also ``interventions``: the share of decisions in which the guard changed
    the rule base's command."""
    ctrl = FuzzyController(rb, "validated")
    collided, speed, taken, interventions = [], [], [], []
    for wi, ws in enumerate(seeds):
        world = generate_world(ws)
        poses = world.sample_free_poses(starts, np.random.default_rng([seed, ws]),
                                        clearance=START_CLEARANCE)
        for ni, n in enumerate(noise):
            res = run_navigation(world, ctrl, starts=poses, goal=None, noise=n,
                                 seed=seed * 7919 + wi * 31 + ni, max_steps=steps, guard=guard)
            collided.append(res.collided)
            speed.append(res.mean_speed())
            taken.append(res.steps)
            if res.intervention_steps is not None:
                interventions.append(res.intervention_steps)
    c = np.concatenate(collided)
    out = {"collision_free": float(np.mean(~c)),
           "mean_speed": float(np.concatenate(speed).mean()), "runs": float(len(c))}
    if interventions:  # guarded: the share of decisions in which the guard acted
        out["interventions"] = float(np.concatenate(interventions).sum()
                                     / max(int(np.concatenate(taken).sum()), 1))
    return out


class _Recording(FuzzyController):
    """A rule base that keeps every input (N, 5) it was asked to act on."""

    def __init__(self, rb: RuleBase) -> None:
        super().__init__(rb, "recorded")
        self.seen: list[np.ndarray] = []

    def inputs(self, ranges: np.ndarray) -> np.ndarray:
        d = super().inputs(ranges)
        self.seen.append(d)
        return d


def inputs_alone(rb: RuleBase, seeds: Sequence[int], *, starts: int, steps: int,
                 seed: int = 0) -> np.ndarray:
    """Every input d (K, 5) the rule base met driving alone over the runs of
    :func:`score_alone` (no noise): where it drives, for rule usage
    (``fuzzy-avoid rulebase diff``)."""
    ctrl = _Recording(rb)
    for wi, ws in enumerate(seeds):
        world = generate_world(ws)
        poses = world.sample_free_poses(starts, np.random.default_rng([seed, ws]),
                                        clearance=START_CLEARANCE)
        run_navigation(world, ctrl, starts=poses, goal=None, noise=0.0,
                       seed=seed * 7919 + wi * 31, max_steps=steps, guard=GUARD_OFF)
    return np.concatenate(ctrl.seen) if ctrl.seen else np.zeros((0, 5))


def tune_validator(worlds: int = 20, starts: int = 10, steps: int = 300,
                   noise: Sequence[float] = (0.0,), seed: int = 0
                   ) -> tuple[Callable[[RuleBase], dict[str, float]], dict[str, Any]]:
    """A scoring function on the ``tune`` split, and its description for provenance."""
    seeds = split_seeds("tune", worlds)
    desc = {"split": "tune", "worlds": worlds, "starts": starts, "steps": steps,
            "noise": list(noise), "seed": seed, "guard": "off (the rule base alone)"}

    def validate(rb: RuleBase) -> dict[str, float]:
        return score_alone(rb, seeds, starts=starts, steps=steps, noise=noise, seed=seed)

    return validate, desc


__all__ = ["START_CLEARANCE", "inputs_alone", "score_alone", "tune_validator"]
