"""Reinforcement learning of the output centres: the modified Sutton-Barto model (§III-C).

The paper's fine-learning phase, eqs. (8)-(18), with Table IV as defaults, vectorised over
N independent learners (one per simulation run; N = 1 is the normal case).  Input
membership functions are frozen; both output centre sets (speed b_1j, steering b_2j) are
tuned through eq. (17).  numpy only: the in-process loop (:mod:`fuzzy_avoid.training.in_process`),
the experiments and the ``trainer`` node all drive the same :class:`ReinforcementLearner`.

One call of :meth:`ReinforcementLearner.step` is one learning step t.  It receives the new
state's five group distances d(t) and whether the transition into it ended the trial, and,
using only time-t quantities on the right-hand sides as printed, computes

* mu_j(t) (eq. 4, frozen breakpoints) and the external reinforcement r(t) (eq. 9);
* the predictions p_m(t) = G(sum_j v_mj(t) mu_j(t)) (eq. 13) and the internal
  reinforcement r^_m(t) = r(t) + gamma p_m(t) - p_m(t-1) (eq. 12, the TD error of 10-11);
* the centres b_mj(t) from omega_mj(t) (eq. 17), the recommended action y_m(t) (eq. 3)
  and the applied action y'_m(t) ~ N(y_m(t), sigma_m(t)) (SPG, eq. 18);
* omega(t+1) (eq. 15), v(t+1) (eq. 14), e(t+1) (eq. 16) and mu_bar(t+1) (eq. 8);

and returns y'(t), the action to apply for the next ΔT.

Where the printed equations are ambiguous the learner takes one reading, offers the others
as :class:`RLParams` options and has a test for each; why, and what each reading measured:
docs/design.md, "Readings of the paper".

* **eqs. (13)/(14)** (``critic_update``): G(x) = 2/(1 + exp(xi x)) - 1 is decreasing, so
  eq. (14) as printed moves p away from its target.  Default ``"gradient"``: the increment
  is taken along the sign of G', v(t+1) = v(t) - beta r^ mu_bar, which moves p toward
  r + gamma p'; ``"printed"`` is the literal form;
* **eq. (16)** (``eligibility``): ``"printed"`` (default) uses the applied action y'_m(t),
  ``"perturbation"`` the classic ASE form y'_m(t) - y_m(t); mu_mj is mu_j, one firing
  strength per rule shared by both outputs;
* **eq. (17)**: b_m is the initial rule base's centres B_1j, B_2j rule by rule (at step 0
  the learner's rule base is its initial one); b_mj = b_m while all omega_mj are 0 (0/0);
  centres are clipped to the universe a rule-base file accepts (:data:`CENTRE_LOW`,
  :data:`CENTRE_HIGH`): the learner acts with, and saves, the clipped centres;
* **eq. (9)**: the same r(t) for both ACEs, also -1 at the step that ends a trial; V_max =
  b_1 + f_1/(k + 1) with Table IV's b_1 (:attr:`RLParams.v_max`).  An *eq. (9) failure* is
  a step at which r = -1 begins (entering the zone); :attr:`_State.failures` counts them;
* **what ends a trial** (``failure``): ``"contact"`` (default), or also an entry into
  eq. (9)'s zone, ``"zone"`` (see :meth:`ReinforcementLearner.step`'s ``failed``);
* **psi** of eq. (18), not in Table IV: 1.0, so after the worst surprise (r^ ~ -2, tau = 0)
  sigma_2 = a_2 e^2 is about one step's whole steering range;
* **applied actions** are clipped to what the robot can do, speed to [0, V_max], steering
  to [y2_min, y2_max]; eq. (16) uses the clipped value ("the actual action applied").

Trial boundaries (§V-B).  The step that reports a collision (or, with ``failure="zone"``, a
zone entry) is terminal: r = -1, r^ = r - p(t-1) (no gamma p(t) term, as in Barto et al.
1983), and the weights are updated with the ending trial's traces -- the failure signal
that blames the rules used at k, k-1, k-2, ...  Then e and mu_bar are zeroed (the
backtracked, reversed pose is no successor of the steps before), p(t-1) becomes the
prediction of the state the new trial starts in, and r^ is kept, so the new trial's first
action is perturbed after the failure (eq. 18).  Weights, counters and the RNG carry on.
At the very first step p(t-1) = 0 and all traces are zero.  Checkpoints
(:mod:`fuzzy_avoid.files.checkpoint`) use :meth:`ReinforcementLearner.state_meta`,
:meth:`~ReinforcementLearner.state_arrays` and :meth:`~ReinforcementLearner.from_state`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import (
    D_MIN,
    RULE_COUNT,
    SPEED_BOUNDS,
    STEER_BOUNDS,
    TIME_STEP,
    Y2_MAX,
    Y2_MIN,
)
from fuzzy_avoid.core.rulebase import RuleBase, ScalarInputs, firing_strengths
from fuzzy_avoid.errors import CheckpointError, InputError

FloatArray = NDArray[np.float64]

#: Smallest normal float: the floor of eq. (17)'s denominator (see centres_from_weights).
_TINY = float(np.finfo(np.float64).tiny)

#: External reinforcement of eq. (9): failure and "otherwise".
R_FAIL = -1.0
R_OK = 0.05

Eligibility = Literal["printed", "perturbation"]
CriticUpdate = Literal["gradient", "printed"]
Failure = Literal["contact", "zone"]


@dataclass(frozen=True)
class RLParams:
    """Table IV (converted to SI) plus the choices the paper leaves open.

    Speeds in m/s, steering per step in rad.  ``tau`` is the default exploration
    threshold; a learner may be given one tau per run instead (Table V sweeps it).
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
    psi: float = 1.0  # eq. (18); not in Table IV, see the module docstring
    eligibility: Eligibility = "printed"  # eq. (16): y' (printed) or y' - y (classic)
    critic_update: CriticUpdate = "gradient"  # eq. (14) along sign(G') or literally
    spg: bool = True  # False: y' = y (the original Sutton-Barto model, no perturbation)
    failure: Failure = "contact"  # what ends a trial: a contact, or entering eq. 9's r = -1 zone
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
        ]
        for name, ok in checks:
            value = getattr(self, name)
            if not (ok and math.isfinite(value)):
                raise InputError(f"RL parameter {name} = {value!r} is out of range")
        if self.eligibility not in ("printed", "perturbation"):
            raise InputError(f"RL parameter eligibility must be 'printed' or 'perturbation', "
                             f"got {self.eligibility!r}")
        if self.critic_update not in ("gradient", "printed"):
            raise InputError(f"RL parameter critic_update must be 'gradient' or 'printed', "
                             f"got {self.critic_update!r}")
        if self.failure not in ("contact", "zone"):
            raise ValueError(f"RL parameter failure must be 'contact' or 'zone', "
                             f"got {self.failure!r}")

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

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "parameters") -> RLParams:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InputError(f"{where}: unknown RL parameter(s) {', '.join(unknown)}")
        return cls(**dict(data))


# -- the equations, on raw arrays (each is tested on a hand-computed step) -------------------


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


# -- the learner ---------------------------------------------------------------------------


@dataclass
class StepStats:
    """What one step produced, per run: for progress lines, Table V and tests."""

    r: FloatArray  # (N,) external reinforcement r(t)
    rhat: FloatArray  # (N, 2) internal reinforcement r^_m(t)
    p: FloatArray  # (N, 2) predictions p_m(t)
    y: FloatArray  # (N, 2) recommended action y_m(t)
    applied: FloatArray  # (N, 2) applied action y'_m(t)
    sigma: FloatArray  # (N, 2) SPG standard deviation sigma_m(t)
    dw_norm: FloatArray  # (N, 2) ||omega_m(t+1) - omega_m(t)||


@dataclass
class _State:
    """Every array that evolves; what a checkpoint stores."""

    w: FloatArray  # (N, 2, 243) ASE weights omega_mj
    v: FloatArray  # (N, 2, 243) ACE weights v_mj
    e: FloatArray  # (N, 2, 243) eligibilities e_mj
    mubar: FloatArray  # (N, 243) rule traces mu_bar_j
    p_prev: FloatArray  # (N, 2) p_m(t-1)
    rhat: FloatArray  # (N, 2) last internal reinforcement (the SPG uses it)
    collisions: NDArray[np.int64]  # (N,) collisions (contacts) reported so far
    failures: NDArray[np.int64]  # (N,) eq. (9) failures: entries into the r = -1 region
    in_zone: NDArray[np.bool_]  # (N,) the last state was in eq. (9)'s failure zone
    trial_steps: NDArray[np.int64]  # (N,) steps since the current trial began
    se: FloatArray  # (N, 2) sum over steps of ||Δω_m|| (Table V's SE_m)
    r_sum: FloatArray  # (N,) sum of r(t)


#: Names of the :class:`_State` arrays, in checkpoint order.
_STATE_ARRAYS = ("w", "v", "e", "mubar", "p_prev", "rhat", "collisions", "failures", "in_zone",
                 "trial_steps", "se", "r_sum")


class _FrozenFiring:
    """Eqs. (2) and (4) for the frozen breakpoints of the RL phase: mu (N, 243).

    For one input (the normal case: one robot) eq. (2) runs on plain floats
    (:class:`fuzzy_avoid.core.rulebase.ScalarInputs`); batches use
    :func:`fuzzy_avoid.core.rulebase.firing_strengths`.  Both give the same values.
    """

    def __init__(self, x: FloatArray) -> None:
        self.x = x
        self.inputs = ScalarInputs(x)

    def __call__(self, d: FloatArray) -> FloatArray:
        if d.shape[0] != 1:
            return firing_strengths(self.x, d)
        ms = self.inputs.memberships(d[0].tolist())
        w = np.multiply.outer(ms[0], ms[1]).ravel()
        for m in ms[2:]:
            w = np.multiply.outer(w, m).ravel()
        return w[None, :]


class ReinforcementLearner:
    """N independent learners tuning the output centres of one initial rule base.

    ``init`` gives the frozen breakpoints and the bases b_m of eq. (17): its speed centres
    B_1j and steering centres B_2j (so at step 0 the learner's rule base *is* ``init``).
    ``taus`` optionally gives one SPG threshold per run (else ``params.tau``).  ``seed``
    seeds the learner's own RNG (v's small initial values and the SPG noise).
    """

    def __init__(self, init: RuleBase, n: int = 1, params: RLParams | None = None, *,
                 seed: int | None = None, taus: ArrayLike | None = None) -> None:
        if n < 1:
            raise InputError(f"need at least one run, got n = {n}")
        self.init = init
        self.n = int(n)
        self.params = p = params if params is not None else RLParams()
        self.seed = seed
        self.t = 0
        self.tau = self._check_taus(taus)
        self.x = np.array(init.breakpoints, dtype=np.float64)
        self._firing = _FrozenFiring(self.x)
        # eq. 17's b_m: the initial rule base's centres, inside the universe of discourse
        self.base = np.clip(np.stack([np.array(init.speed), np.array(init.steer)]),
                            CENTRE_LOW[:, None], CENTRE_HIGH[:, None])
        self._f = np.array([p.f1, p.f2])
        self._a = np.array([p.a1, p.a2])
        self._lo = np.array([0.0, Y2_MIN])
        self._hi = np.array([p.v_max, Y2_MAX])
        self.rng = np.random.default_rng(seed)
        shape = (self.n, 2, RULE_COUNT)
        self.state = _State(
            w=np.zeros(shape),
            v=self.rng.uniform(-p.v_init, p.v_init, size=shape),
            e=np.zeros(shape),
            mubar=np.zeros((self.n, RULE_COUNT)),
            p_prev=np.zeros((self.n, 2)),
            rhat=np.zeros((self.n, 2)),
            collisions=np.zeros(self.n, dtype=np.int64),
            failures=np.zeros(self.n, dtype=np.int64),
            in_zone=np.zeros(self.n, dtype=bool),
            trial_steps=np.zeros(self.n, dtype=np.int64),
            se=np.zeros((self.n, 2)),
            r_sum=np.zeros(self.n),
        )
        self.last: StepStats | None = None

    def _check_taus(self, taus: ArrayLike | None) -> FloatArray:
        if taus is None:
            return np.full(self.n, self.params.tau)
        arr = np.array(taus, dtype=np.float64).reshape(-1)
        if arr.size == 1:
            arr = np.full(self.n, float(arr[0]))
        if arr.shape != (self.n,):
            raise InputError(f"taus must be one value or {self.n} values, got {arr.size}")
        if not ((arr >= 0) & (arr <= 1)).all():
            raise InputError(f"every tau must be in [0, 1], got {arr.tolist()}")
        return arr

    # -- one learning step ----------------------------------------------------------------

    def _mask(self, value: ArrayLike | None, name: str) -> NDArray[np.bool_]:
        if value is None:
            return np.zeros(self.n, dtype=bool)
        mask = np.asarray(value, dtype=bool).reshape(-1)
        if mask.shape != (self.n,):
            raise ValueError(f"{name} must have {self.n} entries, got {mask.size}")
        return mask

    def _states(self, d: ArrayLike) -> tuple[FloatArray, bool]:
        dd = np.asarray(d, dtype=np.float64)
        single = dd.ndim == 1
        dd = dd.reshape(self.n, -1) if single else dd
        if dd.shape != (self.n, 5):
            raise InputError(f"d must have shape ({self.n}, 5), got {np.shape(d)}")
        if not np.isfinite(dd).all():
            raise InputError("d must be finite group distances in metres (eq. 1)")
        return dd, single

    def zone_entries(self, d: ArrayLike) -> NDArray[np.bool_]:
        """Which runs *enter* eq. (9)'s failure zone with the state d (N, 5): (N,).

        In the zone (min_i d_i < d_min + V_max ΔT) while the last state given to
        :meth:`step` was not.  With ``params.failure == "zone"`` such an entry ends the
        trial: the driver applies the simulator's collision policy to those runs and
        passes them as ``failed`` to :meth:`step` with the state they were moved to.
        """
        dd, _ = self._states(d)
        if self.t == 0:  # the first state: a robot that starts in the zone did not enter it
            return np.zeros(self.n, dtype=bool)
        return in_failure_zone(dd, self.params.danger_distance) & ~self.state.in_zone

    def step(self, d: ArrayLike, collided: ArrayLike | None = None,
             failed: ArrayLike | None = None) -> FloatArray:
        """One learning step on the new state d(t) (N, 5) m; returns y'(t) (N, 2).

        ``collided[i]`` says that run i's transition into d(t) ended in a collision (the
        simulator has already backtracked; d is the backtracked pose's state).
        ``failed[i]`` says that run i's transition entered eq. (9)'s failure zone and the
        trial ended there (``failure="zone"``; the driver has applied the collision policy,
        d is the state the robot was moved to).  Both are terminal (r = -1, a new trial
        begins); only ``collided`` counts as a collision.  For N = 1, d may be (5,) and the
        result is then (2,).  :attr:`last` holds the step's :class:`StepStats`.
        """
        dd, single = self._states(d)
        hit = self._mask(collided, "collided")
        fail = self._mask(failed, "failed")
        out = self._step(dd, hit, fail)
        return out[0] if single else out

    def _step(self, d: FloatArray, hit: NDArray[np.bool_],
              failed: NDArray[np.bool_]) -> FloatArray:
        p, s = self.params, self.state
        mu = self._firing(d)  # (N, 243), eq. 4
        mu3 = mu[:, :, None]
        zone = in_failure_zone(d, p.danger_distance)
        end = hit | failed  # the trial ends here (a contact, or a zone entry: failure="zone")
        r = external_reinforcement(d, end, p.danger_distance)  # eq. 9
        pred = bistable(np.matmul(s.v, mu3)[:, :, 0], p.xi)  # eq. 13, p(t)
        rhat = r[:, None] + p.gamma * pred - s.p_prev  # eq. 12 (the TD error of eqs. 10-11)
        if end.any():  # a failed state is terminal: no gamma p(t) term (eq. 12)
            rhat[end] = r[end, None] - s.p_prev[end]

        b = centres_from_weights(self.base, s.w, self._f, p.k,  # eq. 17, from omega(t)
                                 low=CENTRE_LOW, high=CENTRE_HIGH)
        y = recommended_action(mu, b)  # eq. 3
        noise = self.rng.standard_normal((self.n, 2))  # drawn every step: stable streams
        sigma = (spg_sigma(rhat, self._a, self.tau, p.psi) if p.spg  # eq. 18
                 else np.zeros((self.n, 2)))
        applied = np.minimum(np.maximum(y + sigma * noise, self._lo), self._hi)  # y' (eq. 18)

        dw = (p.alpha * rhat)[:, :, None] * s.e  # eq. 15
        s.w += dw
        dw_norm = np.sqrt(np.matmul(dw[:, :, None, :], dw[:, :, :, None])[:, :, 0, 0])  # Table V SE
        sign = -1.0 if p.critic_update == "gradient" else 1.0  # sign of G' (see docstring)
        s.v += ((sign * p.beta) * rhat)[:, :, None] * s.mubar[:, None, :]  # eq. 14

        if end.any():  # a new trial starts: forget the ended trial's traces
            s.e[end] = 0.0
            s.mubar[end] = 0.0
        act = applied if p.eligibility == "printed" else applied - y  # eq. 16's y' (or y' - y)
        s.e *= p.delta
        s.e += ((1.0 - p.delta) * act)[:, :, None] * mu[:, None, :]  # eq. 16
        s.mubar *= p.lam
        s.mubar += (1.0 - p.lam) * mu  # eq. 8
        s.p_prev = pred
        s.rhat = rhat

        s.collisions += hit
        # eq. (9) failures: r = -1 begins (from outside the zone: a contact, a zone entry)
        s.failures += ((end | zone) if self.t else end) & ~s.in_zone
        s.in_zone = zone
        s.trial_steps += 1
        s.trial_steps[end] = 0
        s.se += dw_norm
        s.r_sum += r
        self.t += 1
        self.last = StepStats(r=r, rhat=rhat, p=pred, y=y, applied=applied, sigma=sigma,
                              dw_norm=dw_norm)
        return applied

    def new_trial(self, runs: ArrayLike) -> None:
        """Start a fresh trial for ``runs`` (indices or a mask) without a failure signal.

        For a robot moved to a new configuration by hand (the paper does this when a robot
        is trapped in a loop): like the very first step, traces and eligibilities are zero
        and p(t-1) = 0, so the next TD error credits nothing before the move.  Weights,
        counters and the RNG carry on.
        """
        idx = np.asarray(runs)
        idx = np.flatnonzero(idx) if idx.dtype == bool else idx.astype(np.intp).ravel()
        s = self.state
        s.e[idx] = 0.0
        s.mubar[idx] = 0.0
        s.p_prev[idx] = 0.0
        s.trial_steps[idx] = 0

    # -- results --------------------------------------------------------------------------

    def centres(self) -> FloatArray:
        """Current b_mj of every run (eq. 17, clipped to the universe), shape (N, 2, 243)."""
        return centres_from_weights(self.base, self.state.w, self._f, self.params.k,
                                    low=CENTRE_LOW, high=CENTRE_HIGH)

    def rulebase(self, run: int = 0, provenance: Mapping[str, Any] | None = None) -> RuleBase:
        """Run ``run``'s current rule base: frozen breakpoints, centres of eq. (17).

        Centres lie within f_m/(k+1) of the initial B_mj (eq. 17) and inside the universe
        of discourse (:data:`CENTRE_LOW`, :data:`CENTRE_HIGH`), so the rule base is always
        one a file accepts.
        """
        b = self.centres()[run]
        prov: dict[str, Any] = {
            "made_by": "fuzzy_avoid.core.reinforcement",
            "rl_steps": self.t,
            "rl_collisions": int(self.state.collisions[run]),
            "rl_eq9_failures": int(self.state.failures[run]),
            "rl_parameters": self.params.to_dict(),
            "rl_tau": float(self.tau[run]),
            "init_provenance": dict(self.init.provenance),
        }
        prov.update(provenance or {})
        return RuleBase(breakpoints=self.x, speed=b[0], steer=b[1], provenance=prov)

    # -- checkpoints ----------------------------------------------------------------------

    def state_arrays(self) -> dict[str, NDArray[Any]]:
        """Every array of the learner's state, plus the frozen inputs it was built from."""
        arrays: dict[str, NDArray[Any]] = {
            name: np.array(getattr(self.state, name)) for name in _STATE_ARRAYS
        }
        arrays["tau"] = self.tau.copy()
        arrays["init_breakpoints"] = self.x.copy()
        arrays["init_speed"] = np.array(self.init.speed)
        arrays["init_steer"] = np.array(self.init.steer)
        return arrays

    def state_meta(self) -> dict[str, Any]:
        """The JSON-able part of the state: parameters, counters, RNG state."""
        return {
            "n": self.n,
            "t": self.t,
            "seed": self.seed,
            "params": self.params.to_dict(),
            "rng": _jsonable_rng_state(self.rng.bit_generator.state),
            "init_provenance": dict(self.init.provenance),
        }

    @classmethod
    def from_state(cls, meta: Mapping[str, Any], arrays: Mapping[str, NDArray[Any]],
                   where: str = "checkpoint") -> ReinforcementLearner:
        """Rebuild a learner exactly as it was when :meth:`state_meta`/`state_arrays` ran."""
        try:
            params = RLParams.from_dict(meta["params"], where)
            n = int(meta["n"])
            init = RuleBase(
                breakpoints=arrays["init_breakpoints"], speed=arrays["init_speed"],
                steer=arrays["init_steer"], provenance=dict(meta.get("init_provenance", {})),
            )
            learner = cls(init, n, params, seed=meta.get("seed"), taus=arrays["tau"])
            for name in _STATE_ARRAYS:
                current = getattr(learner.state, name)
                value = np.array(arrays[name], dtype=current.dtype)
                if value.shape != current.shape:
                    raise CheckpointError(
                        f"{where}: array {name} has shape {value.shape}, expected "
                        f"{current.shape}"
                    )
                setattr(learner.state, name, value)
            learner.t = int(meta["t"])
            learner.rng.bit_generator.state = meta["rng"]
        except KeyError as exc:
            raise CheckpointError(f"{where}: missing field {exc.args[0]!r}") from None
        except (TypeError, ValueError) as exc:
            if isinstance(exc, CheckpointError):
                raise
            raise CheckpointError(f"{where}: {exc}") from None
        return learner

    def copy(self) -> ReinforcementLearner:
        """An independent learner in exactly this state (same future, same RNG stream)."""
        return ReinforcementLearner.from_state(
            json.loads(json.dumps(self.state_meta())), self.state_arrays()
        )


def _jsonable_rng_state(state: Mapping[str, Any]) -> dict[str, Any]:
    """numpy's bit-generator state with numpy scalars turned into Python ints."""
    def conv(v: Any) -> Any:
        if isinstance(v, Mapping):
            return {k: conv(x) for k, x in v.items()}
        if isinstance(v, np.integer):
            return int(v)
        return v
    return conv(state)


__all__ = [
    "CENTRE_HIGH",
    "CENTRE_LOW",
    "R_FAIL",
    "R_OK",
    "RLParams",
    "ReinforcementLearner",
    "StepStats",
    "bistable",
    "centres_from_weights",
    "external_reinforcement",
    "in_failure_zone",
    "recommended_action",
    "spg_sigma",
]
