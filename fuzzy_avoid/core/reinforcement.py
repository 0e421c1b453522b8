"""Reinforcement learning of the output centres: the modified Sutton-Barto model (§III-C).

The paper's fine-learning phase, eqs. (8)-(18), with Table IV as defaults, vectorised over
N runs (one per simulated robot; N = 1 is the normal case).  Input membership functions
are frozen; both output centre sets (speed b_1j, steering b_2j) are tuned through eq. (17).
numpy only: the in-process loops (:mod:`fuzzy_avoid.training`), the experiments and the
``trainer`` node all drive the same :class:`ReinforcementLearner`.

The N runs are independent learners (one rule base each), or -- with ``shared`` -- N robots
gathering experience for ONE rule base: every run keeps its own traces, eligibilities and
predictions, and the weights omega and v are one set updated from all of them.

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

Where the printed equations are ambiguous, and where this project changed the method so
that it learns, the learner takes one reading and offers the others as
:class:`~fuzzy_avoid.core.rl_params.RLParams` options, each with a test; why, and what each
measured: docs/design.md, "Readings of the paper" and "Making RL learn".  The defaults:

* **eqs. (13)/(14)**: eq. (14) along the slope of G (G as printed is decreasing);
* **eq. (16)**: the applied action y'_m(t); mu_mj is mu_j, one strength per rule;
* **eq. (17)**: b_m is the initial rule base's centres rule by rule; b_mj = b_m while all
  omega_mj are 0 (0/0); centres are clipped to the universe a rule-base file accepts
  (:data:`CENTRE_LOW`, :data:`CENTRE_HIGH`); with ``centres="additive"`` to what the robot
  can be given instead (speed [0, V_max], steering [y2_min, y2_max]);
* **eq. (9)**: the same r(t) for both ACEs, also -1 at the step that ends a trial; V_max =
  b_1 + f_1/(k + 1) with Table IV's b_1.  An *eq. (9) failure* is a step at which r = -1
  begins (entering the zone); :attr:`_State.failures` counts them;
* **psi** of eq. (18), not in Table IV: 1.0;
* **applied actions** are clipped to what the robot can do, speed to [0, V_max], steering
  to [y2_min, y2_max]; eq. (16) uses the clipped value ("the actual action applied").

Trial boundaries (§V-B).  The step that reports a collision (or, with ``failure`` ``zone``
or ``entry``, a zone entry) is terminal: r = -1, r^ = r - p(t-1) (no gamma p(t) term, as in
Barto et al. 1983), and the weights are updated with the ending trial's traces -- the
failure signal that blames the rules used at k, k-1, k-2, ...  Then e and mu_bar are zeroed
(the next pose is no successor of the steps before), p(t-1) becomes the prediction of the
state the new trial starts in, and r^ is kept, so the new trial's first action is perturbed
after the failure (eq. 18).  Weights, counters and the RNG carry on.  At the very first step
p(t-1) = 0 and all traces are zero.  Checkpoints (:mod:`fuzzy_avoid.files.checkpoint`) use
:meth:`ReinforcementLearner.state_meta`, :meth:`~ReinforcementLearner.state_arrays` and
:meth:`~ReinforcementLearner.from_state`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import RULE_COUNT, Y2_MAX, Y2_MIN
from fuzzy_avoid.core.rl_equations import (
    CENTRE_HIGH,
    CENTRE_LOW,
    additive_centres,
    bistable,
    centres_from_weights,
    external_reinforcement,
    in_failure_zone,
    progress_reward,
    recommended_action,
    spg_sigma,
)
from fuzzy_avoid.core.rl_params import R_FAIL, R_OK, RLParams
from fuzzy_avoid.core.rulebase import RuleBase, ScalarInputs, firing_strengths
from fuzzy_avoid.errors import CheckpointError, InputError

FloatArray = NDArray[np.float64]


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

    w: FloatArray  # (N, 2, 243) ASE weights omega_mj ((1, 2, 243) when shared)
    v: FloatArray  # (N, 2, 243) ACE weights v_mj ((1, 2, 243) when shared)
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
    last_speed: FloatArray  # (N,) applied speed of the last action (the progress reward)


#: Names of the :class:`_State` arrays, in checkpoint order.
_STATE_ARRAYS = ("w", "v", "e", "mubar", "p_prev", "rhat", "collisions", "failures", "in_zone",
                 "trial_steps", "se", "r_sum", "last_speed")
#: Arrays a checkpoint written before they existed may lack (they start at zero then).
_OPTIONAL_ARRAYS = ("last_speed",)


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
        # the universe of the centres: the file's; for additive centres what the robot can
        # be given (the applied action's range: speed [0, V_max], steering [y2_min, y2_max])
        additive = p.centres == "additive"
        self._c_lo = self._lo.copy() if additive else CENTRE_LOW
        self._c_hi = self._hi.copy() if additive else CENTRE_HIGH
        self.rng = np.random.default_rng(seed)
        shape = (self.n, 2, RULE_COUNT)
        weights = (1 if p.shared else self.n, 2, RULE_COUNT)
        self.state = _State(
            w=np.zeros(weights),
            v=self.rng.uniform(-p.v_init, p.v_init, size=weights),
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
            last_speed=np.zeros(self.n),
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
        passes them as ``failed`` to :meth:`step` with the state they were moved to; with
        ``"entry"`` the driver passes them as ``failed`` with this very state.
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
        trial ended there (``failure="zone"``: the driver has applied the collision policy,
        d is the state the robot was moved to; ``"entry"``: d is the state entered).  Both
        are terminal (r = -1, a new trial begins); only ``collided`` counts as a collision.
        For N = 1, d may be (5,) and the result is then (2,).  :attr:`last` holds the
        step's :class:`StepStats`.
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
        if p.firing == "normalised":  # each rule's share of eq. (3)'s output
            total = mu.sum(axis=1, keepdims=True)
            mu = np.divide(mu, total, out=np.zeros_like(mu), where=total > 0.0)
        mu3 = mu[:, :, None]
        zone = in_failure_zone(d, p.danger_distance)
        end = hit | failed  # the trial ends here (a contact, or a zone entry)
        if p.failure == "entry":  # only the entry is a failure; the robot goes on in the zone
            r = np.where(end, R_FAIL, R_OK)
        else:
            r = external_reinforcement(d, end, p.danger_distance)  # eq. 9
        if p.reward == "progress":
            r = np.where(r == R_FAIL, R_FAIL, progress_reward(s.last_speed, p.b1))
        pred = bistable(np.matmul(s.v, mu3)[:, :, 0], p.xi)  # eq. 13, p(t)
        rhat = r[:, None] + p.gamma * pred - s.p_prev  # eq. 12 (the TD error of eqs. 10-11)
        if end.any():  # a failed state is terminal: no gamma p(t) term (eq. 12)
            rhat[end] = r[end, None] - s.p_prev[end]

        b = self.centres()  # eq. 17, from omega(t)
        y = recommended_action(mu, b)  # eq. 3
        noise = self.rng.standard_normal((self.n, 2))  # drawn every step: stable streams
        sigma = (spg_sigma(rhat, self._a, self.tau, p.psi) if p.spg  # eq. 18
                 else np.zeros((self.n, 2)))
        drawn = sigma * noise
        applied = np.minimum(np.maximum(y + drawn, self._lo), self._hi)  # y' (eq. 18)

        dw = (self.alpha() * rhat)[:, :, None] * s.e  # eq. 15
        sign = -1.0 if p.critic_update == "gradient" else 1.0  # sign of G' (see docstring)
        dv = ((sign * p.beta) * rhat)[:, :, None] * s.mubar[:, None, :]  # eq. 14
        if p.shared:  # one rule base: the runs' steps pooled (RLParams.shared)
            dw = dw.sum(axis=0, keepdims=True)
            dv = dv.mean(axis=0, keepdims=True) * math.sqrt(self.n)
        s.w += dw
        if p.centres == "additive":  # keep omega where its centre is: no wind-up at a bound
            np.clip(s.w, self._c_lo[None, :, None] - self.base[None],
                    self._c_hi[None, :, None] - self.base[None], out=s.w)
        dw_norm = np.sqrt(np.matmul(dw[:, :, None, :], dw[:, :, :, None])[:, :, 0, 0])  # Table V SE
        dw_norm = np.broadcast_to(dw_norm, (self.n, 2))
        s.v += dv

        if end.any():  # a new trial starts: forget the ended trial's traces
            s.e[end] = 0.0
            s.mubar[end] = 0.0
        act = {"printed": applied, "perturbation": applied - y,  # eq. 16's y', y' - y
               "noise": drawn}[p.eligibility]  # or the SPG's draw
        s.e *= p.delta
        s.e += ((1.0 - p.delta) * act)[:, :, None] * mu[:, None, :]  # eq. 16
        s.mubar *= p.lam
        s.mubar += (1.0 - p.lam) * mu  # eq. 8
        s.p_prev = pred
        s.rhat = rhat
        s.last_speed = applied[:, 0].copy()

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

    def alpha(self) -> float:
        """Eq. (15)'s alpha at this step: constant, or annealed (``RLParams.anneal``)."""
        p = self.params
        if not p.anneal:
            return p.alpha
        learned = self.t * (self.n if p.shared else 1)
        return p.alpha * p.anneal / (p.anneal + learned)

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
        """Current b_mj (eq. 17 or additive, clipped to the universe), (N, 2, 243).

        With ``shared`` there is one rule base: the shape is (1, 2, 243).
        """
        if self.params.centres == "additive":
            return additive_centres(self.base, self.state.w, self._c_lo, self._c_hi)
        return centres_from_weights(self.base, self.state.w, self._f, self.params.k,
                                    low=self._c_lo, high=self._c_hi)

    def rulebase(self, run: int = 0, provenance: Mapping[str, Any] | None = None) -> RuleBase:
        """Run ``run``'s current rule base: frozen breakpoints, centres of eq. (17).

        Centres lie within f_m/(k+1) of the initial B_mj (eq. 17; additive centres within
        the universe) and inside the universe of discourse (:data:`CENTRE_LOW`,
        :data:`CENTRE_HIGH`), so the rule base is always one a file accepts.  With
        ``shared`` there is one rule base (``run`` must be 0): its provenance counts the
        steps, contacts and failures of all runs.
        """
        s = self.state
        if self.params.shared:
            if run != 0:
                raise InputError(f"a shared learner has one rule base (run 0), not run {run}")
            b = self.centres()[0]
            runs = slice(None)
        else:
            b = self.centres()[run]
            runs = slice(run, run + 1)
        prov: dict[str, Any] = {
            "made_by": "fuzzy_avoid.core.reinforcement",
            "rl_steps": self.t * (self.n if self.params.shared else 1),
            "rl_collisions": int(s.collisions[runs].sum()),
            "rl_eq9_failures": int(s.failures[runs].sum()),
            "rl_parameters": self.params.to_dict(),
            "rl_tau": float(self.tau[runs].mean()),
            "init_provenance": dict(self.init.provenance),
        }
        if self.params.shared:
            prov["rl_robots"] = self.n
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
            "rng": jsonable_rng_state(self.rng.bit_generator.state),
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
                if name not in arrays and name in _OPTIONAL_ARRAYS:
                    continue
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


def jsonable_rng_state(state: Mapping[str, Any]) -> dict[str, Any]:
    """numpy's bit-generator state (or any nested dict) with numpy ints as Python ints."""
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
    "jsonable_rng_state",
    "recommended_action",
    "spg_sigma",
]
