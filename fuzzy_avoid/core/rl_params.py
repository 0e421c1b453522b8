"""The reinforcement learner's parameters: Table IV in SI units, and the readings it offers.

Every choice the paper leaves open, and every change this project makes to the method so
that it learns, is one field of :class:`RLParams` with the paper's literal form available:
the defaults are the paper as printed (with the readings docs/design.md argues for), and
:data:`SHARED_RECIPE` collects the changes of the shared-experience recipe that
``train-rl`` and the ``trainer`` use by default (docs/design.md, "Making RL learn").
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, Literal

from fuzzy_avoid.core.constants import D_MIN, TIME_STEP
from fuzzy_avoid.errors import InputError

#: External reinforcement of eq. (9): failure and "otherwise".
R_FAIL = -1.0
R_OK = 0.05

Eligibility = Literal["printed", "perturbation", "noise"]
CriticUpdate = Literal["gradient", "printed"]
Failure = Literal["contact", "zone", "entry"]
Centres = Literal["eq17", "additive"]
Reward = Literal["eq9", "progress"]
Firing = Literal["raw", "normalised"]

_CHOICES: dict[str, tuple[str, ...]] = {
    "eligibility": ("printed", "perturbation", "noise"),
    "critic_update": ("gradient", "printed"),
    "failure": ("contact", "zone", "entry"),
    "centres": ("eq17", "additive"),
    "reward": ("eq9", "progress"),
    "firing": ("raw", "normalised"),
}


@dataclass(frozen=True)
class RLParams:
    """Table IV (converted to SI) plus the choices the paper leaves open.

    Speeds in m/s, steering per step in rad.  ``tau`` is the default exploration
    threshold; a learner may be given one tau per run instead (Table V sweeps it).

    The readings (each documented in docs/design.md, "Readings of the paper"):

    * ``eligibility`` (eq. 16): the applied action y' (``printed``), the perturbation
      y' - y after the clip (``perturbation``), or the SPG's draw itself before the clip
      (``noise``: zero mean whatever the clip does, so a biased critic cannot drift the
      centres);
    * ``critic_update`` (eq. 14): along the slope of G (``gradient``) or as printed;
    * ``failure`` (what ends a trial): a contact (``contact``); also an entry into eq. (9)'s
      zone with the robot moved back as after a contact (``zone``); or an entry into the
      zone where the robot goes on from where it is and only the entry is a failure
      (``entry``: what a robot without a simulator can do);
    * ``centres`` (eq. 17): the normalised map of eq. (17) (``eq17``), or b_mj = b_m +
      omega_mj within what the robot can be given, speed [0, V_max] and steering
      [y2_min, y2_max] (``additive``: alpha is then a learning rate in the units of the
      output, and no centre asks for more than the robot does);
    * ``reward`` (eq. 9): 0.05 whenever no failure (``eq9``), or 0.05 scaled by the applied
      speed up to Table IV's b_1 (``progress``: standing still earns nothing);
    * ``firing``: the rule strengths mu_j of eq. (4) as they are (``raw``) or divided by
      their sum (``normalised``: each rule's share of the output, eq. 3);
    * ``shared``: all N runs learn ONE rule base (one omega, one v) from their pooled
      experience; the actor's step is the sum of the runs' eq. (15) steps, the critic's the
      mean of their eq. (14) steps times sqrt(N);
    * ``anneal``: 0 keeps eq. (15)'s alpha constant (the paper); T > 0 lowers it to
      alpha T / (T + s) after s learning steps (of all runs together when shared), so the
      centres settle instead of wandering with the exploration noise.
    """

    a1: float = 0.03  # SPG scale for speed (3 cm/s)
    a2: float = math.pi / 50  # SPG scale for steering (rad)
    lam: float = 0.5  # lambda, rule-trace decay (eq. 8)
    b1: float = 0.15  # Table IV's b_1 (15 cm/s): sets V_max (eq. 9); eq. 17's base is B_1j
    beta: float = 0.8  # ACE learning rate (eq. 14)
    alpha: float = 0.8  # ASE learning rate (eq. 15)
    tau: float = 0.25  # SPG threshold (eq. 18)
    delta: float = 0.85  # eligibility decay (eq. 16)
    gamma: float = 0.95  # discount rate (eqs. 10-12)
    f1: float = 0.15  # range of the speed centres (15 cm/s)
    f2: float = math.pi / 5  # range of the steering centres (rad)
    k: float = 0.2  # eq. (17)
    xi: float = 1.5  # slope of G (eq. 13)
    psi: float = 1.0  # eq. (18); not in Table IV, see docs/design.md
    eligibility: Eligibility = "printed"  # eq. (16): y', y' - y, or the SPG's draw
    critic_update: CriticUpdate = "gradient"  # eq. (14) along sign(G') or literally
    spg: bool = True  # False: y' = y (the original Sutton-Barto model, no perturbation)
    failure: Failure = "contact"  # what ends a trial (see the class docstring)
    centres: Centres = "eq17"  # eq. (17) as printed, or additive centres
    reward: Reward = "eq9"  # eq. (9) as printed, or with the progress term
    firing: Firing = "raw"  # mu_j as eq. (4) gives them, or normalised to sum 1
    shared: bool = False  # one rule base learned from all N runs' experience
    anneal: float = 0.0  # learning steps T of alpha's decay alpha T / (T + s); 0: constant
    v_init: float = 0.01  # ACE weights start uniform in [-v_init, v_init] ("small nonzero")
    time_step: float = TIME_STEP  # ΔT of eq. (9)

    def __post_init__(self) -> None:
        checks = [
            ("a1", self.a1 >= 0), ("a2", self.a2 >= 0), ("lam", 0 <= self.lam < 1),
            ("b1", self.b1 > 0), ("beta", self.beta > 0), ("alpha", 0 < self.alpha <= 1),
            ("tau", 0 <= self.tau <= 1), ("delta", 0 <= self.delta < 1),
            ("gamma", 0 < self.gamma < 1), ("f1", self.f1 > 0), ("f2", self.f2 > 0),
            ("k", self.k > 0), ("xi", self.xi > 0), ("psi", self.psi >= 0),
            ("v_init", self.v_init >= 0), ("time_step", self.time_step > 0),
            ("anneal", self.anneal >= 0),
        ]
        for name, ok in checks:
            value = getattr(self, name)
            if not (ok and math.isfinite(value)):
                raise InputError(f"RL parameter {name} = {value!r} is out of range")
        for name, allowed in _CHOICES.items():
            value = getattr(self, name)
            if value not in allowed:
                raise InputError(f"RL parameter {name} must be one of "
                                 f"{', '.join(repr(a) for a in allowed)}, got {value!r}")
        for name in ("spg", "shared"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"RL parameter {name} must be true or false, "
                                 f"got {getattr(self, name)!r}")

    @property
    def v_max(self) -> float:
        """Eq. (9)'s V_max: b_1 + f_1/(k+1), the largest speed eq. (17) allows from b_1.

        A constant of the method (the robot's speed bound in eq. 9 and the clip of the
        applied speed), independent of the initial rule base's speeds.
        """
        return self.b1 + self.f1 / (self.k + 1.0)

    @property
    def danger_distance(self) -> float:
        """Eq. (9): r = -1 when some group distance is below d_min + V_max ΔT (m)."""
        return D_MIN + self.v_max * self.time_step

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def changed(self) -> dict[str, Any]:
        """The fields that differ from the paper's defaults (for provenance and reports)."""
        base = RLParams()
        return {f.name: getattr(self, f.name) for f in fields(self)
                if getattr(self, f.name) != getattr(base, f.name)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "parameters") -> RLParams:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InputError(f"{where}: unknown RL parameter(s) {', '.join(unknown)}")
        try:
            return cls(**dict(data))
        except TypeError as exc:
            raise InputError(f"{where}: {exc}") from None


#: The shared-experience recipe (docs/design.md, "Making RL learn"): what ``train-rl`` and
#: the ``trainer`` use unless told ``--recipe paper``.  Table IV's other numbers are kept.
SHARED_RECIPE: dict[str, Any] = {
    "a1": 0.06,  # twice Table IV's SPG scales: more exploration per step
    "a2": math.pi / 25,
    "eligibility": "noise",
    "failure": "entry",
    "centres": "additive",
    "reward": "progress",
    "firing": "normalised",
    "shared": True,
    "anneal": 1_000_000.0,
}

#: Recipe name -> RLParams changes.  ``paper`` is the paper as printed (with the readings
#: of docs/design.md); ``shared`` the recipe above.
RECIPES: dict[str, dict[str, Any]] = {"paper": {}, "shared": SHARED_RECIPE}


def recipe_params(name: str, **changes: Any) -> RLParams:
    """The RLParams of recipe ``name`` with ``changes`` on top."""
    if name not in RECIPES:
        raise InputError(f"unknown RL recipe {name!r} (known: {', '.join(RECIPES)})")
    return replace(RLParams(**RECIPES[name]), **changes)


__all__ = [
    "RECIPES",
    "R_FAIL",
    "R_OK",
    "SHARED_RECIPE",
    "Centres",
    "CriticUpdate",
    "Eligibility",
    "Failure",
    "Firing",
    "RLParams",
    "Reward",
    "recipe_params",
]
