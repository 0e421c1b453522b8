"""Random and adversarial rule bases for the guard's "any rule base" property (issue 20.4).

The guard (:mod:`fuzzy_avoid.core.safety`) must keep the robot off every obstacle whatever
rule base it sits behind, so its tests and benchmark drive the batch simulator with rule
bases no learner would make: full speed straight ahead, full speed in a full turn, full
speed straight back toward the last obstacle's side (steering at the clip), and random
output centres over the whole universe the file format allows.  :func:`guarded_contacts`
runs them, guarded, from random free starts in generated worlds and counts the runs that
touched an obstacle.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fuzzy_avoid.core.constants import SPEED_BOUNDS, STEER_BOUNDS, Y2_MAX
from fuzzy_avoid.core.decision import FuzzyController
from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.safety import GUARD_ON, GuardConfig
from fuzzy_avoid.experiments.evaluation import run_navigation
from fuzzy_avoid.files.rulebase_json import load_rulebase
from sim_node.worldgen import generate_world

#: Clearance (m) of the random starts from every obstacle, as the held-out experiment uses.
START_CLEARANCE = 0.30


def adversarial_rule_bases(random_count: int = 4, seed: int = 20) -> dict[str, RuleBase]:
    """Name -> rule base: ``straight`` (every rule: top speed, no steering), ``turn_left``
    and ``turn_right`` (top speed, steering at the clip), and ``random_K`` (centres drawn
    uniformly over the speed and steering universes)."""
    base = load_rulebase("paper-initial")
    n = base.speed.size
    top = SPEED_BOUNDS[1]
    made = {"straight": base.replace(speed=np.full(n, top), steer=np.zeros(n)),
            "turn_left": base.replace(speed=np.full(n, top), steer=np.full(n, Y2_MAX)),
            "turn_right": base.replace(speed=np.full(n, top), steer=np.full(n, -Y2_MAX))}
    rng = np.random.default_rng(seed)
    for k in range(random_count):
        made[f"random_{k}"] = base.replace(speed=rng.uniform(*SPEED_BOUNDS, n),
                                           steer=rng.uniform(*STEER_BOUNDS, n))
    return made


def guarded_contacts(rule_bases: dict[str, RuleBase], world_seeds: list[int], *,
                     starts: int, steps: int, seed: int = 0, noise: float = 0.0,
                     guard: GuardConfig = GUARD_ON) -> dict[str, dict[str, Any]]:
    """Per rule base: ``runs``, ``collided`` (runs that touched an obstacle), ``distance_m``
    (mean path length: the guard must not pass by freezing every robot) and the world
    seeds where a run collided."""
    out: dict[str, dict[str, Any]] = {
        name: {"runs": 0, "collided": 0, "distance_m": 0.0, "worlds_hit": []}
        for name in rule_bases}
    for ws in world_seeds:
        world = generate_world(ws)
        poses = world.sample_free_poses(starts, np.random.default_rng([seed, ws]),
                                        clearance=START_CLEARANCE)
        for name, rb in rule_bases.items():
            res = run_navigation(world, FuzzyController(rb, name=name), starts=poses,
                                 goal=None, noise=noise, seed=seed * 7919 + ws,
                                 max_steps=steps, guard=guard)
            row = out[name]
            hit = int(res.collided.sum())
            row["runs"] += res.runs
            row["collided"] += hit
            row["distance_m"] += float(res.path_length.sum())
            if hit:
                row["worlds_hit"].append(ws)
    for row in out.values():
        row["distance_m"] = row["distance_m"] / max(row["runs"], 1)
    return out


__all__ = ["START_CLEARANCE", "adversarial_rule_bases", "guarded_contacts"]
