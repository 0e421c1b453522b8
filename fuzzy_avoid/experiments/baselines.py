"""What the learned rule base is compared with: named controllers for Tables VI and VII.

Every baseline has the interface of :class:`fuzzy_avoid.core.decision.Controller`
(raw REP 117 scans in, speed and steering per step out) and runs inside the same navigator, so the
tables measure the obstacle-avoidance module and nothing else:

=====================  ===================================================================
name                   what
=====================  ===================================================================
``default``            the shipped rule base -- the mixed method (supervised, then RL)
``paper-initial``      the paper's starting point (Table II breakpoints, even centres)
``supervised``         supervised learning only, on the shipped bags (``train-sl``)
``reinforcement``      reinforcement learning only, no supervised start (``train-rl``)
``potential-field``    a classical reactive method: virtual force field on the sonars
=====================  ===================================================================

The supervised-only and RL-only rule bases are files under ``fuzzy_avoid/data/baselines/``
with their provenance (the exact command that made them).  A rule-base file path is also
accepted as a controller name.

Potential field (Khatib 1986; the sonar form of Borenstein & Koren's virtual force field):
each sonar k with an echo at range l_k (centre distance r_k = R_v + l_k) pushes the robot
away along its axis with a repulsion eta (1/r_k - 1/r_0) / r_k^2 for r_k < r_0; a unit
attraction pulls straight ahead (the navigator adds the goal, as for the fuzzy module).
Steering per step = the force's bearing clipped to ±30°; speed = v_max scaled down
linearly from d_slow to d_stop by the nearest echo within ±45° of the heading.
NaN (unusable) readings count as very near (l_min), as in the avoidance node.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fuzzy_avoid.core.constants import L_MAX, L_MIN, ROBOT_RADIUS, Y2_MAX, Y2_MIN
from fuzzy_avoid.core.sensing import SONAR_ANGLES, clean_ranges
from fuzzy_avoid.errors import BaselineMissingError, InputError
from fuzzy_avoid.experiments.evaluation import Controller, FuzzyController
from fuzzy_avoid.files.rulebase_json import load_rulebase

FloatArray = NDArray[np.float64]

#: Where the cached baseline rule bases live (with their provenance inside).
BASELINE_DIR = Path(__file__).resolve().parent.parent / "data" / "baselines"

#: The comparison set, in table order, with one-line descriptions.
BASELINES: dict[str, str] = {
    "default": "mixed method: supervised then reinforcement (the shipped default)",
    "paper-initial": "the paper's initial rule base (Table II), no learning",
    "supervised": "supervised learning only (GDRFPA on the shipped bags)",
    "reinforcement": "reinforcement learning only (no supervised start)",
    "potential-field": "classical potential field on the sonars (not learned)",
}


@dataclass(frozen=True)
class PotentialFieldParams:
    """Parameters of :class:`PotentialField` (SI units); see the module docstring."""

    eta: float = 0.25
    influence: float = 1.2
    v_max: float = 0.25
    d_slow: float = 1.0
    d_stop: float = 0.30
    front: float = math.radians(45.0)


class PotentialField:
    """Classical reactive potential-field obstacle avoidance on the 24 sonars."""

    def __init__(self, params: PotentialFieldParams | None = None,
                 name: str = "potential-field") -> None:
        self.params = params or PotentialFieldParams()
        self.name = name
        self._cos = np.cos(SONAR_ANGLES)
        self._sin = np.sin(SONAR_ANGLES)
        self._front = np.abs(SONAR_ANGLES) <= self.params.front + 1e-9

    def act(self, ranges: FloatArray) -> tuple[FloatArray, FloatArray]:
        p = self.params
        raw = np.asarray(ranges, dtype=np.float64).reshape(-1, 24)
        cleaned, usable = clean_ranges(raw)
        echo = (raw != np.inf) | ~usable
        r = ROBOT_RADIUS + np.where(usable, cleaned, L_MIN)
        mag = np.where(echo & (r < p.influence), p.eta * (1.0 / r - 1.0 / p.influence) / r**2,
                       0.0)
        fx = 1.0 - (mag * self._cos).sum(axis=1)
        fy = -(mag * self._sin).sum(axis=1)
        steer = np.clip(np.arctan2(fy, fx), Y2_MIN, Y2_MAX)
        nearest = np.where(echo, r, ROBOT_RADIUS + L_MAX)[:, self._front].min(axis=1)
        scale = np.clip((nearest - p.d_stop) / (p.d_slow - p.d_stop), 0.0, 1.0)
        return p.v_max * scale, steer


def baseline_path(name: str) -> Path:
    """The cached rule-base file of a learned baseline (``supervised``, ``reinforcement``)."""
    return BASELINE_DIR / f"{name}.json"


def controller(name: str) -> Controller:
    """The controller called ``name`` (a :data:`BASELINES` key or a rule-base file path).

    Raises :class:`BaselineMissingError` for a learned baseline whose file does not exist yet.
    """

    if name == "potential-field":
        return PotentialField()
    if name in ("default", "paper-initial"):
        return FuzzyController(load_rulebase(name), name)
    if name in ("supervised", "reinforcement"):
        path = baseline_path(name)
        if not path.is_file():
            raise BaselineMissingError(
                f"baseline '{name}': {path} does not exist yet (see "
                f"{BASELINE_DIR / 'README.md'} for the command that produces it)"
            )
        return FuzzyController(load_rulebase(path), name)
    path = Path(name)
    if path.suffix == ".json" or path.exists():
        return FuzzyController(load_rulebase(path), path.stem)
    raise InputError(f"unknown controller '{name}' (choose from {', '.join(BASELINES)} or "
                     "give a rule-base JSON file)")


def available(names: list[str] | None = None) -> tuple[list[Controller], dict[str, str]]:
    """Load the controllers ``names`` (default: all :data:`BASELINES`) that exist.

    Returns the controllers and, for each missing one, why it is missing.
    """
    out: list[Controller] = []
    missing: dict[str, str] = {}
    for name in names or list(BASELINES):
        try:
            out.append(controller(name))
        except BaselineMissingError as exc:
            missing[name] = str(exc)
    return out, missing


__all__ = [
    "BASELINES",
    "BASELINE_DIR",
    "BaselineMissingError",
    "PotentialField",
    "PotentialFieldParams",
    "available",
    "baseline_path",
    "controller",
]
