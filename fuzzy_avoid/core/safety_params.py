"""The safety layer's parameters (:mod:`fuzzy_avoid.core.safety` says what each rule does
with them); kept apart so the layer's module stays about the layer."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from fuzzy_avoid.core.constants import ROBOT_RADIUS, TIME_STEP, Y2_MAX
from fuzzy_avoid.errors import InputError


@dataclass(frozen=True)
class SafetyParams:
    """Parameters of the safety layer (SI units; see the module docstring).

    ``time_to_contact`` (s): the smallest time to contact allowed for a move (the filter's
    delay is added to it); ``stop_distance`` (m): contact distance that is never used up;
    ``lateral_margin`` (m): added to R_v for the swept path; ``creep_speed`` (m/s): below
    this allowed speed the robot counts as blocked and turns in place; ``turn_step`` (rad
    per step): the turn in place; ``release_distance`` (m): free path straight ahead
    (beyond ``stop_distance``) that ends the turn; ``commit_steps``: steps after a
    release without steering back toward the escaped side; ``side_memory_steps``: a new
    block within this many steps of a release turns the same way; ``memory_steps`` and
    ``memory_range`` (m): how long and how near echoes are remembered (0 steps: no
    memory); ``blocked_scans`` and ``blocked_window``: a sonar blocked or unusable in at
    least ``blocked_scans`` of the last ``blocked_window`` raw scans counts as blocked
    whatever the filter says (rule 5; 0: never; the window is at least ``blocked_scans``);
    ``max_steer`` (rad per step): the turn limit; ``time_step`` (s): dT.

    Raises :class:`fuzzy_avoid.errors.InputError` naming the field at fault.
    """

    time_to_contact: float = 1.0
    stop_distance: float = 0.05
    lateral_margin: float = 0.02
    creep_speed: float = 0.02
    turn_step: float = math.radians(30.0)
    release_distance: float = 0.30
    commit_steps: int = 4
    side_memory_steps: int = 20
    memory_steps: int = 6
    memory_range: float = 0.6
    blocked_scans: int = 3
    blocked_window: int = 9
    max_steer: float = Y2_MAX
    time_step: float = TIME_STEP

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type == "int":
                if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
                    raise InputError(f"{f.name} must be an integer >= 0, got {v!r}")
            elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"{f.name} must be a finite number, got {v!r}")
        for name in ("time_to_contact", "time_step", "max_steer", "turn_step"):
            if not getattr(self, name) > 0:
                raise InputError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("stop_distance", "lateral_margin", "creep_speed", "release_distance",
                     "memory_range"):
            if not getattr(self, name) >= 0:
                raise InputError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.max_steer > Y2_MAX + 1e-12:
            raise InputError(f"max_steer must be <= {Y2_MAX:.4f} rad (30deg per step), got "
                             f"{self.max_steer!r}")
        if self.turn_step > self.max_steer + 1e-12:
            raise InputError(f"turn_step {self.turn_step} exceeds max_steer {self.max_steer}")

    @property
    def radius(self) -> float:
        """Half width of the swept path (m): R_v + lateral_margin."""
        return ROBOT_RADIUS + self.lateral_margin


__all__ = ["SafetyParams"]
