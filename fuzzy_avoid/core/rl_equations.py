"""The equations of the reinforcement phase (§III-C) on raw arrays, each tested by hand.

eq. (9) (the external reinforcement and its failure zone), eq. (13)'s bi-stable G, eq. (17)
(output centres from the ASE weights) and its additive alternative, eq. (18) (the SPG's
standard deviation) and eq. (3) with the learner's centres.  :mod:`fuzzy_avoid.core.
reinforcement` composes them into one learning step; shapes are (N runs, 2 outputs, 243
rules) unless said otherwise.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import SPEED_BOUNDS, STEER_BOUNDS
from fuzzy_avoid.core.rl_params import R_FAIL, R_OK

FloatArray = NDArray[np.float64]

#: Smallest normal float: the floor of eq. (17)'s denominator (see centres_from_weights).
_TINY = float(np.finfo(np.float64).tiny)


def bistable(x: ArrayLike, xi: float) -> FloatArray:
    """G(x) = 2/(1 + exp(xi x)) - 1 (eq. 13), computed as -tanh(xi x/2) (no overflow)."""
    return -np.tanh(0.5 * xi * np.asarray(x, dtype=np.float64))


def in_failure_zone(d: FloatArray, danger_distance: float) -> NDArray[np.bool_]:
    """Eq. (9)'s failure condition on the state: min_i d_i < d_min + V_max ΔT.  (N,)"""
    return np.asarray(d.min(axis=1) < danger_distance)


def external_reinforcement(d: FloatArray, collided: NDArray[np.bool_],
                           danger_distance: float) -> FloatArray:
    """Eq. (9): -1 if min_i d_i < d_min + V_max ΔT or the step collided, else 0.05. (N,)"""
    fail = collided | in_failure_zone(d, danger_distance)
    return np.where(fail, R_FAIL, R_OK)


#: Universe of discourse of the output centres (speed m/s, steering rad): the bounds a
#: rule-base file accepts (:mod:`fuzzy_avoid.files.rulebase_json`).  Eq. (17) keeps b_mj within
#: f_m/(k+1) of b_m; from a base already near a bound that can leave the universe, so the
#: learner clips to it (see ReinforcementLearner).
CENTRE_LOW = np.array([SPEED_BOUNDS[0], STEER_BOUNDS[0]])
CENTRE_HIGH = np.array([SPEED_BOUNDS[1], STEER_BOUNDS[1]])


def centres_from_weights(base: FloatArray, w: FloatArray, f: FloatArray, k: float, *,
                         low: FloatArray | None = None,
                         high: FloatArray | None = None) -> FloatArray:
    """Eq. (17): b_mj = b_m + omega_mj f_m / (k max_j |omega_mj| + |omega_mj|).

    ``base`` (2, 243), ``w`` (N, 2, 243), ``f`` (2,); returns (N, 2, 243).  Where every
    omega_mj of an output is 0 the fraction is 0/0; it is defined as 0 (b_mj = b_m).  (The
    denominator is 0 only there: otherwise it is at least k max_j |omega_mj| > 0, so
    flooring it at the smallest normal float changes nothing else.)  ``low``/``high``
    (2,), when given, clip each output's centres to its universe of discourse.
    """
    aw = np.abs(w)
    den = aw.max(axis=2, keepdims=True)
    den *= k
    den = den + aw
    np.maximum(den, _TINY, out=den)
    frac = np.divide(w, den, out=den)
    frac *= f[None, :, None]
    frac += base[None]
    if low is not None and high is not None:
        np.clip(frac, low[None, :, None], high[None, :, None], out=frac)
    return frac


def spg_sigma(rhat: FloatArray, a: FloatArray, tau: FloatArray, psi: float) -> FloatArray:
    """Eq. (18): sigma_m = a_m (exp(-psi r^_m) - tau) where that is positive, else 0.

    ``rhat`` (N, 2), ``a`` (2,), ``tau`` (N,).  The exponent is capped at 50 (e^50 is far
    beyond any clip) so an absurd r^ cannot overflow.
    """
    g = np.exp(np.minimum(-psi * rhat, 50.0)) - tau[:, None]
    return np.where(g > 0.0, a[None, :] * g, 0.0)


def recommended_action(mu: FloatArray, b: FloatArray) -> FloatArray:
    """Eq. (3) with the learner's centres: y_m = sum_j mu_j b_mj / sum_j mu_j, (N, 2).

    Where no rule fires the output is (0, 0), as in :mod:`fuzzy_avoid.core.rulebase`.
    """
    num = np.matmul(b, mu[:, :, None])[:, :, 0]
    den = mu.sum(axis=1)
    if (den > 0.0).all():
        return num / den[:, None]
    return np.where(den[:, None] > 0.0, num / np.where(den > 0.0, den, 1.0)[:, None], 0.0)


def progress_reward(speed: FloatArray, b1: float) -> FloatArray:
    """The ``progress`` reading of eq. (9)'s "otherwise": 0.05 x min(v'/b_1, 1), (N,).

    ``speed`` is the applied speed of the action that led to the state (m/s).  A robot
    that stands still earns nothing; one that drives at Table IV's b_1 (the speed of the
    supervised phase) or faster earns eq. (9)'s 0.05, so speed is worth having up to b_1
    and no further.
    """
    return R_OK * np.clip(np.asarray(speed, dtype=np.float64) / b1, 0.0, 1.0)


def additive_centres(base: FloatArray, w: FloatArray, low: FloatArray,
                     high: FloatArray) -> FloatArray:
    """The ``additive`` reading of eq. (17): b_mj = b_m + omega_mj within [low_m, high_m].

    ``base`` (2, 243), ``w`` (N, 2, 243), ``low``/``high`` (2,); returns (N, 2, 243).
    Unlike eq. (17) this is not scale-free: alpha of eq. (15) is a learning rate in the
    units of each output, and a weight's change moves its centre by as much.
    """
    return np.clip(base[None] + w, low[None, :, None], high[None, :, None])


__all__ = [
    "CENTRE_HIGH",
    "CENTRE_LOW",
    "additive_centres",
    "bistable",
    "centres_from_weights",
    "external_reinforcement",
    "in_failure_zone",
    "progress_reward",
    "recommended_action",
    "spg_sigma",
]
