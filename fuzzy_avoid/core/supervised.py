"""Supervised learning of the rule base from demonstrations (§III-A, §III-B, §V-A).

Three descent rules on J = ½ (ȳ2 - ȳ2d)² (eq. 5), each learning the breakpoints x_ri and
the steering centres b_2j together (the speed centres b_1j are not touched: the
demonstrations carry no speed target):

* ``dr`` -- the delta rule (6a, 6b);
* ``gdr`` -- the general delta rule with momentum α (7a, 7b);
* ``gdrfpa`` -- the GDR whose η and α are adapted every iteration by the Table I fuzzy
  controller (:mod:`fuzzy_avoid.core.adaptation`) from CE and CCE, E = ȳ2 - ȳ2d.

**Normalisation and ρ.**  Everything is done in normalised parameters:

    x̄ = (x - x_min) / (x_max - x_min),  d̄ likewise,
    b̄ = (b - y_min) / (y_max - y_min),  ȳ likewise,

and the descent is x̄ ← x̄ - η ∂J/∂x̄, b̄ ← b̄ - κ η ∂J/∂b̄ (plus α Δ(k-1) for the GDR),
κ a fixed weight of the centre step (below).  The fuzzy system is invariant under this
change of variables (eq. 2 uses only ratios of distances, eq. 3 is an affine combination
of the centres), so the trajectory of (x̄, b̄) does not depend on the unit of length or of
angle: a run in metres and the same run in centimetres take identical normalised steps
(tested).  In physical units the step is

    Δx_ri = -η (x_max - x_min)² ∂J/∂x_ri = -η ρ ∂J'/∂x_ri,
    Δb_2j = -κ η (y_max - y_min)² ∂J/∂b_2j = -κ η ∂J'/∂b_2j,
    ρ = (x_max - x_min)² / (y_max - y_min)²,

with J' = ½ (y2 - y2d)² the squared error in physical output units (rad²).  So the
paper's ρ is exactly the denormalisation of the breakpoint step (6a, 7a) when J is
written in output units.  Eqs. (6b, 7b) print ρ on the centre step too; read literally
in the project's SI units (m, rad: ρ = 3.29) that is κ = 3.29, and this is our default
(``Settings.centre_gain`` = :data:`PAPER_LITERAL_CENTRE_GAIN`).  κ is a constant of the
method, not recomputed from the units, so the descent stays unit-invariant (a literal ρ
in the paper's centimetres would be 32 900 and diverge).  κ = 1, one η for every
normalised parameter, is the other natural choice; `fuzzy-avoid experiment fig8`
measures both on the Fig. 8 pair (docs/design.md, "Eqs. (6)–(7)").

**Constraints (projection).**  After every update the breakpoints of each input are put
back into the feasible set

    0 ≤ x̄1 ≤ x̄2,  x̄2 + w ≤ x̄3 ≤ x̄4 ≤ x̄5,  x̄5 + w ≤ x̄6 ≤ x̄7 ≤ 1,

with w = :data:`MIN_GAP` (0.1 of the range, 19 cm).  "Ordered" is the chain order of
Tables II and III (x1 ≤ x2 ≤ ... ≤ x7: VN before NR before FR), which implies the order
eq. (2) needs (x1 ≤ x3, x2 ≤ x4 ≤ x6, x5 ≤ x7); the two gaps keep VN overlapping NR and NR
overlapping FR, so at every distance some set of every input is positive (no coverage
gap, see :func:`fuzzy_avoid.core.rulebase.coverage_gaps`), and they make every ramp at least
w wide, so no membership becomes a step and d μ / d x̄ stays below 1/w.  Why w = 0.1:
the on-line scheme fits every pair to 0.1°, and a narrow ramp lets one pair drag a
breakpoint across the range in a few iterations (the ESE then jumps); the paper's
learned sets (Table III) overlap by at least 30 cm, so w = 19 cm does not exclude them.
The looser order that eq. (2) alone needs (x1 ≤ x3, x2 ≤ x4 ≤ x6, x5 ≤ x7) lets single
pairs drag the sets across each other.  What the choice measured: docs/design.md,
"Breakpoint constraints".

The projection is the exact Euclidean one: with z = x̄ - c, c = (0, 0, w, w, w, 2w, 2w),
the set is {0 ≤ z1 ≤ z2 ≤ ... ≤ z7 ≤ 1 - 2w}, a bounded monotone cone, onto which the
projection is the isotonic regression of z (pool-adjacent-violators) clipped to
[0, 1 - 2w].  A feasible point is left untouched; when only a bound was crossed the
projection is the clip.  Steering centres are clipped to [y2_min, y2_max] (b̄ in [0, 1]).

**η and α.**  DR uses α = 0.  GDRFPA adapts them before each update once the pair has
three errors (E_k, E_{k-1}, E_{k-2}, so CE and CCE are defined) and keeps them within
:data:`ETA_BOUNDS` (the paper's 0 < η ≤ 1; at least 0.01 so learning never stops) and
:data:`ALPHA_BOUNDS` (momentum below 0.9, where the heavy-ball iteration stays well damped).

**On-line scheme (§V-A).**  Pairs are presented in order; each gets up to 20 iterations
or until J ≤ 1.389e-6.  The momentum term and the CE/CCE memory start afresh with every
pair (they describe the descent on that pair), and so do η and α (``carry_rates`` False,
the default): each pair's descent starts from the initial η, α, as the Fig. 8 run does,
and GDRFPA adapts them within the pair.  Why not carry the adapted rates over: on
consecutive pairs that are already nearly fitted every CE is "small", Table I raises η
and α pair after pair, and the large steps that follow fit each new pair at the expense
of the others.  With Fig. 5's e chosen from the error changes of a descent
(:mod:`fuzzy_avoid.core.adaptation`), carried-over rates make the held-out steering error
worse; restarted, it is no worse than with the paper's e and carried rates (docs/design.md,
"Fig. 5").
The ensemble square error ESE_N = mean_{m ≤ N} J_m, evaluated with the parameters after
pair N, is computed exactly (batch inference over the whole history) every
``report_every`` pairs and after the last.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.adaptation import AdaptationController
from fuzzy_avoid.core.constants import (
    BREAKPOINT_COUNT,
    GROUP_COUNT,
    J_CONVERGED,
    ONLINE_MAX_ITERATIONS,
    RULE_COUNT,
    X_MAX,
    X_MIN,
    Y2_MAX,
    Y2_MIN,
)
from fuzzy_avoid.core.rulebase import RuleBase, gradients_one, infer_raw
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]
Algorithm = Literal["dr", "gdr", "gdrfpa"]
ALGORITHMS: tuple[Algorithm, ...] = ("gdrfpa", "gdr", "dr")

#: Overlap kept between VN and NR and between NR and FR (so also the smallest ramp width),
#: as a fraction of x_max - x_min (19 cm in SI; see the module docstring for why).
MIN_GAP = 0.1
#: Bounds on the adapted learning rate and momentum (GDRFPA), and on user-given values.
ETA_BOUNDS = (0.01, 1.0)
ALPHA_BOUNDS = (0.0, 0.9)


@dataclass(frozen=True)
class Units:
    """The frame the descent is normalised in: breakpoint range and output range.

    ``x_min``/``x_max`` in the unit of the breakpoints and distances (metres in the
    project; any unit works), ``y_min``/``y_max`` in the unit of the steering output.
    """

    x_min: float = X_MIN
    x_max: float = X_MAX
    y_min: float = Y2_MIN
    y_max: float = Y2_MAX

    def __post_init__(self) -> None:
        if not (self.x_max > self.x_min and self.y_max > self.y_min):
            raise InputError(f"need x_min < x_max and y_min < y_max, got {self}")

    @property
    def x_span(self) -> float:
        return self.x_max - self.x_min

    @property
    def y_span(self) -> float:
        return self.y_max - self.y_min

    @property
    def rho(self) -> float:
        """The paper's ρ = (x_max - x_min)² / (y_max - y_min)² (applies to x_ri, see above)."""
        return self.x_span**2 / self.y_span**2


#: The project's units: metres and radians per step (Table II, §V-A).
SI = Units()
#: ``Settings.centre_gain`` that reproduces eqs. (6b, 7b) read literally in SI units.
PAPER_LITERAL_CENTRE_GAIN = SI.rho


@dataclass(frozen=True)
class Settings:
    """How to descend.

    ``eta``, ``alpha``: (initial) learning rate and momentum.  ``max_iterations`` and
    ``j_converged``: the per-pair stopping rule (§V-A: 20 and 1.389e-6).
    ``carry_rates``: GDRFPA's adapted η, α carry over to the next pair, or (default)
    start again from ``eta``, ``alpha`` at every pair (see the module docstring).
    ``centre_gain`` κ multiplies the step of the normalised centres b̄ (see the module
    docstring): the default :data:`PAPER_LITERAL_CENTRE_GAIN` = 3.29 is eqs. (6b, 7b)
    read literally in SI units; 1 is the plain normalised descent with one η for all
    parameters.
    """

    algorithm: Algorithm = "gdrfpa"
    eta: float = 0.2
    alpha: float = 0.2
    max_iterations: int = ONLINE_MAX_ITERATIONS
    j_converged: float = J_CONVERGED
    controller: AdaptationController = field(default_factory=AdaptationController)
    carry_rates: bool = False
    centre_gain: float = PAPER_LITERAL_CENTRE_GAIN

    def __post_init__(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise InputError(f"algorithm must be one of {ALGORITHMS}, got {self.algorithm!r}")
        if not ETA_BOUNDS[0] <= self.eta <= ETA_BOUNDS[1]:
            raise InputError(f"eta must be in [{ETA_BOUNDS[0]}, {ETA_BOUNDS[1]}], got {self.eta}")
        if not ALPHA_BOUNDS[0] <= self.alpha <= ALPHA_BOUNDS[1]:
            raise InputError(
                f"alpha must be in [{ALPHA_BOUNDS[0]}, {ALPHA_BOUNDS[1]}], got {self.alpha}"
            )
        if self.max_iterations < 1:
            raise InputError(f"max_iterations must be >= 1, got {self.max_iterations}")
        if not self.j_converged >= 0:
            raise InputError(f"j_converged must be >= 0, got {self.j_converged}")
        if not (math.isfinite(self.centre_gain) and self.centre_gain > 0):
            raise InputError(f"centre_gain must be a positive number, got {self.centre_gain}")


def _offsets(gap: float) -> FloatArray:
    return np.array([0.0, 0.0, gap, gap, gap, 2 * gap, 2 * gap])[:, None]


def _isotonic(z: list[float]) -> list[float]:
    """Least-squares non-decreasing fit of a short sequence (pool adjacent violators)."""
    means: list[float] = []
    sizes: list[int] = []
    for v in z:
        means.append(v)
        sizes.append(1)
        while len(means) > 1 and means[-2] > means[-1]:
            m2, n2 = means.pop(), sizes.pop()
            m1, n1 = means.pop(), sizes.pop()
            means.append((m1 * n1 + m2 * n2) / (n1 + n2))
            sizes.append(n1 + n2)
    out: list[float] = []
    for m, n in zip(means, sizes, strict=True):
        out.extend([m] * n)
    return out


def project_breakpoints(xn: FloatArray, gap: float = MIN_GAP) -> FloatArray:
    """Euclidean projection of normalised breakpoints (7, 5) onto the feasible set.

    See the module docstring.  Returns ``xn`` itself when it is feasible.
    """
    off = _offsets(gap)
    z = xn - off
    upper = 1.0 - 2.0 * gap
    monotone = (np.diff(z, axis=0) >= -_TOL).all(axis=0)
    if monotone.all():
        if z.min() >= -_TOL and z.max() <= upper + _TOL:
            return xn
        return np.clip(z, 0.0, upper) + off
    for i in np.flatnonzero(~monotone):
        z[:, i] = _isotonic(z[:, i].tolist())
    return np.clip(z, 0.0, upper) + off


#: Rounding slack of the feasibility test inside the projection.
_TOL = 1e-13


@dataclass
class PairResult:
    """One pair's descent: updates made, whether J reached the criterion, J per iteration.

    ``j`` holds J before each update and, last, J after the last update when the pair
    converged (so len(j) = iterations + 1 then, = iterations when it ran out).
    """

    iterations: int
    converged: bool
    j: list[float]
    eta: list[float] = field(default_factory=list)
    alpha: list[float] = field(default_factory=list)


class Learner:
    """The descent state: normalised x̄ (7, 5) and b̄ (243,), η, α, per-pair memory.

    ``breakpoints`` and ``steer`` are in the units of ``units`` (metres and rad in the
    project, but centimetres or degrees work the same: pass matching ``units``).
    """

    def __init__(
        self,
        breakpoints: ArrayLike,
        steer: ArrayLike,
        *,
        units: Units = SI,
        settings: Settings | None = None,
    ) -> None:
        self.units = units
        self.settings = settings or Settings()
        x = np.array(breakpoints, dtype=np.float64)
        b = np.array(steer, dtype=np.float64)
        if x.shape != (BREAKPOINT_COUNT, GROUP_COUNT):
            raise InputError(f"breakpoints must have shape (7, 5), got {x.shape}")
        if b.shape != (RULE_COUNT,):
            raise InputError(f"steer must have shape (243,), got {b.shape}")
        if not (np.isfinite(x).all() and np.isfinite(b).all()):
            raise InputError("breakpoints and steering centres must be finite")
        self.xn = project_breakpoints((x - units.x_min) / units.x_span).copy()
        # Centres as gradients_one wants them, (243, 2); only column 1 (steering) is used.
        self._b = np.zeros((RULE_COUNT, 2))
        self._b[:, 1] = np.clip((b - units.y_min) / units.y_span, 0.0, 1.0)
        self.eta = self.settings.eta
        self.alpha = 0.0 if self.settings.algorithm == "dr" else self.settings.alpha

    # -- views in the learner's units ---------------------------------------------------
    @property
    def bn(self) -> FloatArray:
        """Normalised steering centres b̄ (243,) (a view: do not modify)."""
        return self._b[:, 1]

    @property
    def breakpoints(self) -> FloatArray:
        return self.units.x_min + self.units.x_span * self.xn

    @property
    def steer(self) -> FloatArray:
        return self.units.y_min + self.units.y_span * self.bn

    def normalise_inputs(self, d: ArrayLike) -> FloatArray:
        return (np.asarray(d, dtype=np.float64) - self.units.x_min) / self.units.x_span

    def normalise_outputs(self, y: ArrayLike) -> FloatArray:
        return (np.asarray(y, dtype=np.float64) - self.units.y_min) / self.units.y_span

    # -- descent -------------------------------------------------------------------------
    def train_pair(
        self,
        d: ArrayLike,
        y2d: float,
        *,
        max_iterations: int | None = None,
        trace: list[tuple[FloatArray, FloatArray]] | None = None,
        record_rates: bool = False,
    ) -> PairResult:
        """Descend on one pair until J ≤ criterion or ``max_iterations`` updates.

        Each update is eqs. (6a, 6b) (DR) or (7a, 7b) (GDR, GDRFPA) on the normalised x̄, b̄,
        with κ on the centre step (module docstring); GDRFPA first adapts η and α by Table I.
        ``trace``, when given, receives (x̄, b̄) copies before the first and after every
        update.  ``record_rates`` keeps η and α as used by each update.
        """
        s = self.settings
        if not s.carry_rates:
            self.eta = s.eta
            self.alpha = 0.0 if s.algorithm == "dr" else s.alpha
        limit = s.max_iterations if max_iterations is None else max_iterations
        dn = self.normalise_inputs(d).ravel()
        ydn = float(self.normalise_outputs(y2d))
        adapt = s.algorithm == "gdrfpa"
        momentum = s.algorithm != "dr"
        controller = s.controller
        threshold = s.j_converged
        centre_gain = s.centre_gain
        prev_dx: FloatArray | None = None
        prev_db: FloatArray | None = None
        errors: list[float] = []
        js: list[float] = []
        etas: list[float] = []
        alphas: list[float] = []
        if trace is not None:
            trace.append((self.xn.copy(), self.bn.copy()))
        iterations = 0
        converged = False
        while True:
            g = gradients_one(self.xn, self._b, dn)  # ∂ȳ2/∂x̄_ri, ∂ȳ2/∂b̄_2j (chain rule)
            err = float(g.outputs[0, 1]) - ydn  # E = ȳ2 - ȳ2d (§III-B)
            j = 0.5 * err * err  # eq. (5): J = ½ (ȳ2 - ȳ2d)²
            js.append(j)
            if j <= threshold:
                converged = True
                break
            if iterations >= limit:
                js.pop()  # J after the last update is not part of the run's record
                break
            errors.append(err)
            if adapt and len(errors) >= 3:
                ce = errors[-1] - errors[-2]  # CE (§III-B)
                cce = ce - (errors[-2] - errors[-3])  # CCE
                d_eta, d_alpha = controller.infer(ce, cce)  # Table I, Fig. 5: GDRFPA
                self.eta = min(max(self.eta + d_eta, ETA_BOUNDS[0]), ETA_BOUNDS[1])
                self.alpha = min(max(self.alpha + d_alpha, ALPHA_BOUNDS[0]), ALPHA_BOUNDS[1])
            eta, alpha = self.eta, self.alpha
            if record_rates:
                etas.append(eta)
                alphas.append(alpha if momentum else 0.0)
            gain = -eta * err  # -η ∂J/∂ȳ2
            step_x = gain * g.d_breakpoints[0, 1]  # eqs. (6a), (7a): -η ∂J/∂x̄_ri
            step_b = (gain * centre_gain) * g.d_centres[0]  # eqs. (6b), (7b): -κ η ∂J/∂b̄_2j
            if prev_dx is not None and prev_db is not None and alpha > 0.0:
                step_x += alpha * prev_dx  # eq. (7a): + α Δx_ri(k-1)
                step_b += alpha * prev_db  # eq. (7b): + α Δb_2j(k-1)
            new_x = project_breakpoints(self.xn + step_x)  # x_ri(k+1), kept ordered
            new_b = self._b[:, 1] + step_b  # b_2j(k+1)
            if new_b.min() < 0.0 or new_b.max() > 1.0:
                np.clip(new_b, 0.0, 1.0, out=new_b)
            if momentum:
                prev_dx = new_x - self.xn
                prev_db = new_b - self._b[:, 1]
            self.xn = new_x
            self._b[:, 1] = new_b
            iterations += 1
            if trace is not None:
                trace.append((self.xn.copy(), self.bn.copy()))
        return PairResult(iterations, converged, js, etas, alphas)

    def errors(self, d: ArrayLike, y2d: ArrayLike) -> FloatArray:
        """Normalised errors ȳ2 - ȳ2d for a batch of pairs (batch inference)."""
        dn = self.normalise_inputs(d)
        if dn.ndim == 1:
            dn = dn[None]
        return infer_raw(self.xn, self._b, np.ascontiguousarray(dn))[:, 1] - np.atleast_1d(
            self.normalise_outputs(y2d)
        )

    def ese(self, d: ArrayLike, y2d: ArrayLike) -> float:
        """Ensemble square error mean ½ (ȳ2 - ȳ2d)² over the given pairs."""
        e = self.errors(d, y2d)
        return float(0.5 * np.mean(e * e)) if e.size else 0.0


def ese_to_degrees(ese: float, units: Units = SI) -> float:
    """The steering error (RMS, degrees) that an ESE stands for: sqrt(2 ESE)·(y range)."""
    return math.degrees(math.sqrt(2.0 * max(ese, 0.0)) * units.y_span)


@dataclass
class OnlineResult:
    """What :func:`train_online` returns."""

    rulebase: RuleBase
    ese_at: NDArray[np.int64]  # numbers of pairs seen when the ESE was computed
    ese: FloatArray
    iterations: NDArray[np.int64]  # per pair
    converged: NDArray[np.bool_]
    final_ese: float
    eta: float
    alpha: float
    seconds: float

    @property
    def final_error_deg(self) -> float:
        return ese_to_degrees(self.final_ese)

    def summary(self) -> dict[str, Any]:
        """JSON-able figures: pairs, ESE, iterations, convergence, rates, time."""
        n = len(self.iterations)
        return {
            "pairs": n,
            "final_ese": self.final_ese,
            "final_error_deg": self.final_error_deg,
            "mean_iterations": float(self.iterations.mean()) if n else 0.0,
            "converged_fraction": float(self.converged.mean()) if n else 0.0,
            "final_eta": self.eta,
            "final_alpha": self.alpha,
            "seconds": self.seconds,
        }


def train_online(
    rulebase: RuleBase,
    d: ArrayLike,
    y2d: ArrayLike,
    *,
    settings: Settings | None = None,
    report_every: int = 200,
    progress: Callable[[int, float], None] | None = None,
    provenance: dict[str, Any] | None = None,
) -> OnlineResult:
    """The on-line scheme of §V-A over pairs (d (N, 5) m, y2d (N,) rad) in order.

    Returns the trained rule base (speed centres unchanged) and the ESE history, computed
    exactly every ``report_every`` pairs and after the last; ``progress(n, ese)`` is called
    at each of those points.
    """
    settings = settings or Settings()
    d_arr = np.asarray(d, dtype=np.float64)
    y_arr = np.asarray(y2d, dtype=np.float64).ravel()
    if d_arr.ndim != 2 or d_arr.shape[1] != GROUP_COUNT or len(d_arr) != len(y_arr):
        raise InputError(f"need d (N, 5) and y2d (N,), got {d_arr.shape} and {y_arr.shape}")
    if not (np.isfinite(d_arr).all() and np.isfinite(y_arr).all()):
        raise InputError("training pairs must be finite")
    if report_every < 1:
        raise InputError(f"report_every must be >= 1, got {report_every}")
    learner = Learner(rulebase.breakpoints, rulebase.steer, settings=settings)
    n = len(y_arr)
    dn_all = np.ascontiguousarray(learner.normalise_inputs(d_arr))
    yn_all = learner.normalise_outputs(y_arr)
    iterations = np.zeros(n, dtype=np.int64)
    converged = np.zeros(n, dtype=bool)
    ese_at: list[int] = []
    ese: list[float] = []
    start = time.perf_counter()
    for m in range(n):
        r = learner.train_pair(d_arr[m], float(y_arr[m]))
        iterations[m] = r.iterations
        converged[m] = r.converged
        if (m + 1) % report_every == 0 or m + 1 == n:
            e = infer_raw(learner.xn, learner._b, dn_all[: m + 1])[:, 1] - yn_all[: m + 1]
            value = float(0.5 * np.mean(e * e))
            ese_at.append(m + 1)
            ese.append(value)
            if progress is not None:
                progress(m + 1, value)
    seconds = time.perf_counter() - start
    prov = dict(rulebase.provenance)
    prov.update(provenance or {})
    trained = rulebase.replace(
        breakpoints=learner.breakpoints, steer=learner.steer, provenance=prov
    )
    return OnlineResult(
        rulebase=trained,
        ese_at=np.array(ese_at, dtype=np.int64),
        ese=np.array(ese),
        iterations=iterations,
        converged=converged,
        final_ese=ese[-1] if ese else 0.0,
        eta=learner.eta,
        alpha=learner.alpha,
        seconds=seconds,
    )


def steering_error_deg(rulebase: RuleBase, d: ArrayLike, y2d: ArrayLike) -> float:
    """RMS steering error in degrees of a rule base on pairs (for held-out evaluation)."""
    d_arr = np.asarray(d, dtype=np.float64)
    if d_arr.size == 0:
        return float("nan")
    y = infer_raw(np.asarray(rulebase.breakpoints), np.asarray(rulebase.centres), d_arr)[:, 1]
    err = y - np.asarray(y2d, dtype=np.float64)
    return math.degrees(float(np.sqrt(np.mean(err * err))))


def held_out_mask(
    n: int,
    fraction: float,
    *,
    seed: int = 0,
    block: int = 50,
    groups: ArrayLike | None = None,
) -> NDArray[np.bool_]:
    """Which of n consecutive pairs to hold out: whole blocks of ``block`` pairs, at random.

    Consecutive pairs of a drive are nearly the same, so holding out single pairs at random
    would test on copies of training pairs; blocks (15 s of driving at ΔT = 0.3 s) are much
    less correlated with the rest.  ``groups`` (e.g. the bag index of each pair) keeps blocks
    inside one group.  round(fraction · blocks) blocks are chosen (at least one when
    fraction > 0 and there are two blocks or more).
    """
    if not 0.0 <= fraction < 1.0:
        raise InputError(f"the held-out fraction must be in [0, 1), got {fraction}")
    if block < 1:
        raise InputError(f"block must be >= 1, got {block}")
    g = np.zeros(n, dtype=np.int64) if groups is None else np.asarray(groups, dtype=np.int64)
    if g.shape != (n,):
        raise InputError(f"groups must have shape ({n},), got {g.shape}")
    position = np.zeros(n, dtype=np.int64)
    for value in np.unique(g):
        idx = np.flatnonzero(g == value)
        position[idx] = np.arange(len(idx)) // block
    keys = np.stack([g, position], axis=1)
    uniq, inverse = np.unique(keys, axis=0, return_inverse=True)
    count = round(fraction * len(uniq))
    if fraction > 0 and count == 0 and len(uniq) >= 2:
        count = 1
    chosen = np.random.default_rng(seed).choice(len(uniq), size=count, replace=False)
    mask = np.zeros(len(uniq), dtype=bool)
    mask[chosen] = True
    return mask[inverse.ravel()]


__all__ = [
    "ALGORITHMS",
    "ALPHA_BOUNDS",
    "ETA_BOUNDS",
    "MIN_GAP",
    "PAPER_LITERAL_CENTRE_GAIN",
    "SI",
    "Learner",
    "OnlineResult",
    "PairResult",
    "Settings",
    "Units",
    "ese_to_degrees",
    "held_out_mask",
    "project_breakpoints",
    "steering_error_deg",
    "train_online",
]
