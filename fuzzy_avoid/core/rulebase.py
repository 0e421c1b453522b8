"""The paper's neural fuzzy system (§II-C, eqs. 2-4): 5 inputs x {VN, NR, FR}, 243 rules.

Conventions (fixed by docs/design.md, relied on by every other module):

* breakpoints ``X`` have shape (7, 5): ``X[r-1, i-1]`` is x_ri in metres, ordered
  x1 <= x3 (VN), x2 <= x4 <= x6 (NR), x5 <= x7 (FR), all in [x_min, x_max];
* rule j (0-based) has labels (l1..l5) with j = 81 l1 + 27 l2 + 9 l3 + 3 l4 + l5,
  VN = 0, NR = 1, FR = 2 -- i.e. C order over a (3, 3, 3, 3, 3) tensor;
* centres ``B`` have shape (243, 2): column 0 the speed centres b_1j (m/s), column 1 the
  steering centres b_2j (rad per step).

Inference is Larsen product + height defuzzification (eqs. 3-4).  Because the firing
strengths are the outer product of five 3-vectors, sum_j mu_j factorises into the product
of the five per-input sums, and sums over rules are tensor contractions: nothing here
loops over the 243 rules.

When no rule fires (possible only for learned breakpoints that leave a gap between two
sets of one input) the output is defined as (0, 0) -- stop, go straight -- and all
gradients are zero there; :func:`coverage_gaps` reports such gaps.

The functions on raw arrays (``memberships``, ``firing_strengths``, ``infer_raw``,
``gradients_raw``, ``gradients_one``) are what the learners call in their inner loops;
:class:`RuleBase` wraps them with validation and metadata.  For ONE input, call
``gradients_one(x, b, d)`` (~25 us; ``gradients_raw`` with N = 1 uses it too) rather than
building a RuleBase per step.  File I/O lives in :mod:`fuzzy_avoid.files.rulebase_json`, FLL
export in :mod:`fuzzy_avoid.files.fll`, pictures in :mod:`fuzzy_avoid.plots.rulebase`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import (
    BREAKPOINT_COUNT,
    GROUP_COUNT,
    LABELS,
    RULE_COUNT,
    SUPERVISED_SPEED,
    X_MAX,
    X_MIN,
    Y2_MAX,
    Y2_MIN,
)
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]

#: Ramps narrower than this (1 nm) are treated as this wide, so a degenerate set is a step.
MIN_WIDTH = 1e-9
#: Rows per block in batch inference: the (27, rows) intermediates stay in L2/L3 cache
#: (measured on the 2-core EPYC dev machine: 8192 beat 2048 by ~30 % and 32768 by ~40 %).
_BLOCK = 8192

#: Table II initial breakpoints (cm): x1 = x2 = 40, x3 = x4 = x5 = 120, x6 = x7 = 200.
PAPER_INITIAL_BREAKPOINTS_CM = (40.0, 40.0, 120.0, 120.0, 120.0, 200.0, 200.0)

#: Labels of every rule, shape (243, 5), values 0 (VN), 1 (NR), 2 (FR).
RULE_LABELS: NDArray[np.intp] = np.array(
    np.unravel_index(np.arange(RULE_COUNT), (3,) * GROUP_COUNT)
).T.copy()


#: For each breakpoint x_1..x_7, the set it shapes: VN (x1, x3), NR (x2, x4, x6), FR (x5, x7).
_SET_OF_BREAKPOINT: NDArray[np.intp] = np.array([0, 1, 0, 1, 2, 1, 2], dtype=np.intp)
#: (15, 243) 0/1 matrix: row 3 i + l marks the rules whose input i has label l.
_LABEL_INDICATOR: FloatArray = (
    RULE_LABELS[None, :, :] == np.arange(3)[:, None, None]
).transpose(2, 0, 1).reshape(3 * GROUP_COUNT, RULE_COUNT).astype(np.float64)
#: (7, 5): row of :data:`_LABEL_INDICATOR` that breakpoint x_ri belongs to (3 i + set).
_MARGINAL_OF_BREAKPOINT: NDArray[np.intp] = (
    3 * np.arange(GROUP_COUNT)[None, :] + _SET_OF_BREAKPOINT[:, None]
)


def rule_index(labels: ArrayLike) -> int:
    """Rule number j (0-based) of a label tuple, given as ints or as 'VN'/'NR'/'FR' names."""
    seq: list[Any] = list(np.asarray(labels, dtype=object).ravel())
    if len(seq) != GROUP_COUNT:
        raise InputError(f"a rule has {GROUP_COUNT} labels, got {len(seq)}")
    if any(isinstance(x, str) and x not in LABELS for x in seq):
        raise InputError(f"labels must be 0..2 or one of {LABELS}, got {seq}")
    codes = [LABELS.index(x) if isinstance(x, str) else int(x) for x in seq]
    if any(not 0 <= c < 3 for c in codes):
        raise InputError(f"labels must be 0..2 or one of {LABELS}, got {seq}")
    return int(np.ravel_multi_index(codes, (3,) * GROUP_COUNT))


def rule_label_text(j: int) -> str:
    """Labels of rule ``j`` as text, e.g. ``'VN VN FR FR NR'``."""
    return " ".join(LABELS[c] for c in RULE_LABELS[j])


def _inverse_widths(x: FloatArray) -> FloatArray:
    """1/width of the four ramps (VN fall, NR rise, NR fall, FR rise), shape (4, 5)."""
    widths = np.stack([x[2] - x[0], x[3] - x[1], x[5] - x[3], x[6] - x[4]])
    return 1.0 / np.maximum(widths, MIN_WIDTH)


def _memberships_t(x: FloatArray, d_t: FloatArray) -> FloatArray:
    """Eq. (2) in the internal layout: d_t (5, N) -> (5, 3, N), samples last.

    Samples go last so that every elementwise loop runs over N, not over 3 labels.
    """
    pivot, slope = _ramp_parameters(x)
    ramps = np.empty((4, *d_t.shape))
    return np.ascontiguousarray(_membership_ramps(pivot, slope, d_t, ramps).transpose(1, 0, 2))


def _outer_chain_t(m_t: FloatArray) -> FloatArray:
    """Outer product over inputs: m_t (k, 3, N) -> (3**k, N), C order over the labels."""
    n = m_t.shape[2]
    w = m_t[0]
    for i in range(1, m_t.shape[0]):
        w = (w[:, None, :] * m_t[i][None, :, :]).reshape(-1, n)
    return w


def memberships(x: FloatArray, d: FloatArray) -> FloatArray:
    """Eq. (2): membership degrees, shape (N, 5, 3) for d of shape (N, 5).

    Below x1 VN is 1, above x7 FR is 1 (the eq. 2 tails), so any finite d is accepted.
    """
    return _memberships_t(x, np.ascontiguousarray(d.T)).transpose(2, 0, 1)


def firing_strengths(x: FloatArray, d: FloatArray) -> FloatArray:
    """Eq. (4): mu_j for every rule, shape (N, 243), for d of shape (N, 5)."""
    return _outer_chain_t(_memberships_t(x, np.ascontiguousarray(d.T))).T


def _ramp_parameters(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Pivot and signed slope of the four ramps, each (4, 5, 1), rows VN, NR-up, FR, NR-down.

    Ramp k at d is ``clip((d - pivot) * slope, 0, 1)``: VN = (x3 - d)/(x3 - x1) is written as
    (d - x3) * (-1/(x3 - x1)), which is the same float (negation is exact), so the batch
    path and :func:`_memberships_t` agree bit for bit.
    """
    inv = _inverse_widths(x)
    pivot = np.stack([x[2], x[1], x[4], x[5]])[:, :, None]
    slope = np.stack([-inv[0], inv[1], inv[3], -inv[2]])[:, :, None]
    return pivot, slope


def _membership_ramps(pivot: FloatArray, slope: FloatArray, d_t: FloatArray,
                     out: FloatArray) -> FloatArray:
    """Eq. (2), the one array kernel: d_t (5, n) -> (3 labels, 5 inputs, n) in ``out``.

    ``out`` (4, 5, n) receives the four ramps clipped to [0, 1]; NR = min(rising, falling)
    then lands in row 1, so rows 0..2 are VN, NR, FR (row 3 is scratch).
    """
    np.subtract(d_t[None], pivot, out=out)
    out *= slope
    np.clip(out, 0.0, 1.0, out=out)
    np.minimum(out[1], out[3], out=out[1])
    return out[:3]


class _InferWorkspace:
    """Scratch arrays for :func:`infer_raw`, allocated once per call and reused per block.

    Reusing them (``out=`` everywhere) avoids a fresh allocation, and the page faults that
    come with it, for every intermediate of every block.
    """

    def __init__(self, rows: int) -> None:
        self.ramps = np.empty((4, GROUP_COUNT, rows))
        self.left = np.empty((3, 3, rows))
        self.mid = np.empty((3, 3, rows))
        self.right = np.empty((9, 3, rows))
        self.partial = np.empty((18, rows))
        self.sums = np.empty((GROUP_COUNT, rows))
        self.den = np.empty(rows)
        self.num = np.empty((2, rows))


def _infer_block(
    pivot: FloatArray, slope: FloatArray, b_split: FloatArray, d: FloatArray,
    ws: _InferWorkspace, out: FloatArray,
) -> None:
    """Eq. (3) for one block of rows d (n, 5), written into ``out`` (n, 2).

    The firing tensor factorises as (l1, l2) x (l3, l4, l5): with P_o[a, c] the centres
    b_o reshaped to (9, 27), the numerator is sum_a A[a] (P_o @ C)[a] where A = mu_1 x mu_2
    (9 values) and C = mu_3 x mu_4 x mu_5 (27 values).  One BLAS product (18 x 27) does the
    heavy part; the (243, n) firing tensor is never built.
    """
    n = d.shape[0]
    m = _membership_ramps(pivot, slope, d.T, ws.ramps[:, :, :n])  # (3 labels, 5 inputs, n)
    left = ws.left[:, :, :n]
    mid = ws.mid[:, :, :n]
    right = ws.right[:, :, :n]
    np.multiply(m[:, 0, None], m[None, :, 1], out=left)
    np.multiply(m[:, 2, None], m[None, :, 3], out=mid)
    np.multiply(mid.reshape(9, 1, n), m[None, :, 4], out=right)
    partial = ws.partial[:, :n]
    np.matmul(b_split, right.reshape(27, n), out=partial)
    p3 = partial.reshape(2, 9, n)
    p3 *= left.reshape(9, n)
    num = ws.num[:, :n]
    np.sum(p3, axis=1, out=num)
    sums = ws.sums[:, :n]
    np.sum(m, axis=0, out=sums)
    den = ws.den[:n]
    np.prod(sums, axis=0, out=den)
    with np.errstate(invalid="ignore", divide="ignore"):
        np.divide(num, den, out=num)
    num[:, den <= 0.0] = 0.0
    out[...] = num.T


def infer_raw(x: FloatArray, b: FloatArray, d: FloatArray) -> FloatArray:
    """Eq. (3) for validated float arrays: d (N, 5) -> (N, 2) = (speed, steer)."""
    pivot, slope = _ramp_parameters(x)
    b_split = np.ascontiguousarray(b.T).reshape(18, 27)  # row 9 o + (3 l1 + l2)
    n = d.shape[0]
    out = np.empty((n, 2))
    ws = _InferWorkspace(min(n, _BLOCK))
    for start in range(0, n, _BLOCK):
        stop = min(start + _BLOCK, n)
        _infer_block(pivot, slope, b_split, d[start:stop], ws, out[start:stop])
    return out


def scalar_memberships(x2: float, x3: float, x5: float, x6: float, i_vn: float, i_up: float,
                       i_down: float, i_fr: float, v: float) -> tuple[float, float, float]:
    """Eq. (2) for ONE input on plain floats: (mu_VN, mu_NR, mu_FR) of distance ``v``.

    The breakpoints x2, x3, x5, x6 and the inverse ramp widths (VN fall, NR rise, NR fall,
    FR rise) of that input are given; x1, x4, x7 enter only through the widths.  The same
    operations as :func:`_memberships_t`, so scalar and batch paths agree bit for bit.
    """
    vn = (x3 - v) * i_vn
    vn = 1.0 if vn > 1.0 else (0.0 if vn < 0.0 else vn)
    up = (v - x2) * i_up
    down = (x6 - v) * i_down
    nr = up if up < down else down
    nr = 0.0 if nr < 0.0 else (1.0 if nr > 1.0 else nr)
    fr = (v - x5) * i_fr
    fr = 1.0 if fr > 1.0 else (0.0 if fr < 0.0 else fr)
    return vn, nr, fr


class ScalarInputs:
    """One rule base's breakpoints as plain floats, for eq. (2) on single inputs.

    numpy's per-call overhead dominates for one input; eq. (2) on five floats is cheaper in
    Python.  Used by the node's inference and by the RL learner with one robot.
    """

    __slots__ = ("cols",)

    def __init__(self, x: FloatArray) -> None:
        inv = _inverse_widths(x)
        self.cols = [(float(x[1, i]), float(x[2, i]), float(x[4, i]), float(x[5, i]),
                      float(inv[0, i]), float(inv[1, i]), float(inv[2, i]), float(inv[3, i]))
                     for i in range(GROUP_COUNT)]

    def memberships(self, d: list[float]) -> list[tuple[float, float, float]]:
        """(VN, NR, FR) degrees of the five inputs ``d``."""
        return [scalar_memberships(*col, v) for col, v in zip(self.cols, d, strict=True)]


class _ScalarModel:
    """Plain-float copy of one rule base for single-input inference (the node's hot path):
    eq. (2) by :class:`ScalarInputs`, only the final 81 x 6 contraction left to numpy."""

    __slots__ = ("b81", "inputs")

    def __init__(self, x: FloatArray, b: FloatArray) -> None:
        self.inputs = ScalarInputs(x)
        self.b81 = np.ascontiguousarray(b.reshape(81, 6))  # column 2 l5 + o

    def infer(self, d: list[float]) -> FloatArray:
        ms = self.inputs.memberships(d)
        total = 1.0
        for vn, nr, fr in ms:
            total *= vn + nr + fr
        if total <= 0.0:
            return np.zeros(2)
        m1, m2, m3, m4, m5 = ms
        a = [p * q for p in m1 for q in m2]
        c = [p * q for p in m3 for q in m4]
        t = (np.multiply.outer(a, c).ravel() @ self.b81).tolist()
        return np.array(
            (
                (t[0] * m5[0] + t[2] * m5[1] + t[4] * m5[2]) / total,
                (t[1] * m5[0] + t[3] * m5[1] + t[5] * m5[2]) / total,
            )
        )


@dataclass(frozen=True)
class Gradients:
    """Analytic derivatives of the outputs at a batch of inputs.

    ``outputs`` (N, 2) are the outputs themselves; ``d_breakpoints`` (N, 2, 7, 5) holds
    d y_m / d x_ri; ``d_centres`` (N, 243) holds d y_m / d b_mj, which is the same for both
    outputs (mu_j / sum mu) and zero across outputs (y_1 does not depend on b_2j).
    """

    outputs: FloatArray
    d_breakpoints: FloatArray
    d_centres: FloatArray


def gradients_raw(x: FloatArray, b: FloatArray, d: FloatArray) -> Gradients:
    """Analytic gradients of eq. (3) w.r.t. breakpoints and centres (the paper omits them).

    With N_m = sum mu_j b_mj, D = sum mu_j = prod_i s_i (s_i = sum_l mu_il):
    d y_m / d mu_il = (d N_m / d mu_il) / D - y_m / s_i, and d mu_il / d x_ri follows from
    the piecewise-linear sets of eq. (2).  At a kink (d exactly on a breakpoint) the
    derivative is taken from one side; on a flat part it is 0.

    A single row (N = 1, the on-line learner's case) goes to :func:`gradients_one`, which
    computes the same values (to rounding, ~1e-16) several times faster.
    """
    if d.shape[0] == 1:
        return gradients_one(x, b, d[0])
    return _gradients_batch(x, b, d)


def gradients_one(x: FloatArray, b: FloatArray, d: ArrayLike) -> Gradients:
    """:func:`gradients_raw` for ONE input d (5 floats): the supervised learner's hot path.

    Returns the same :class:`Gradients` as the batch path, with N = 1 arrays, equal to it
    up to rounding (~1e-16).  ``d`` must be finite (checked: a ValueError names the input);
    ``x`` (7, 5) and ``b`` (243, 2) are trusted, as in the other raw functions.

    Eq. (2) and d mu / d x run on Python floats (numpy's per-call cost dominates for five
    numbers).  The contraction uses d mu_j / d mu_il = mu_j / mu_il for the rules j with
    label l at input i, so d y_o / d mu_il = S[o, i, l] / mu_il with
    S[o, i, l] = sum_{j: l_i(j) = l} (b_oj - y_o) mu_j / D -- all fifteen marginal sums S
    come from ONE (15 x 243) product with a constant 0/1 matrix.  The division is safe:
    d mu_il / d x_ri is non-zero only where mu_il > 0.
    """
    values = np.asarray(d, dtype=np.float64).ravel().tolist()
    if len(values) != GROUP_COUNT:
        raise InputError(f"gradients_one takes {GROUP_COUNT} inputs, got {len(values)}")
    min_width = MIN_WIDTH
    ms: list[tuple[float, float, float]] = []
    cols: list[tuple[float, ...]] = []  # per input: d mu / d x_r divided by that mu
    total = 1.0
    for i, ((x1, x2, x3, x4, x5, x6, x7), v) in enumerate(
        zip(x.T.tolist(), values, strict=True)
    ):
        if not math.isfinite(v):
            raise InputError(f"input d{i + 1} is {v}: inputs must be finite distances in metres")
        w = x3 - x1
        i_vn = 1.0 / (w if w > min_width else min_width)
        w = x4 - x2
        i_up = 1.0 / (w if w > min_width else min_width)
        w = x6 - x4
        i_down = 1.0 / (w if w > min_width else min_width)
        w = x7 - x5
        i_fr = 1.0 / (w if w > min_width else min_width)
        vn, nr, fr = scalar_memberships(x2, x3, x5, x6, i_vn, i_up, i_down, i_fr, v)
        ms.append((vn, nr, fr))
        total *= vn + nr + fr
        # The open linear pieces, in the same cases as the batch path.
        c1 = c3 = c2 = c4 = c6 = c5 = c7 = 0.0
        if 0.0 < vn < 1.0:
            c1 = i_vn
            c3 = (1.0 - vn) * i_vn / vn
        if nr > 0.0:
            if x2 < v <= x4:
                c2 = -(1.0 - nr) * i_up / nr
                c4 = -i_up
            elif x4 < v < x6:
                c4 = i_down
                c6 = (1.0 - nr) * i_down / nr
        if 0.0 < fr < 1.0:
            c5 = -(1.0 - fr) * i_fr / fr
            c7 = -i_fr
        cols.append((c1, c2, c3, c4, c5, c6, c7))
    if total <= 0.0:
        return Gradients(
            outputs=np.zeros((1, 2)),
            d_breakpoints=np.zeros((1, 2, BREAKPOINT_COUNT, GROUP_COUNT)),
            d_centres=np.zeros((1, RULE_COUNT)),
        )
    (a1, a2, a3), m2, (c1_, c2_, c3_), m4, m5 = ms
    left = [p * q for p in (a1, a2, a3) for q in m2]  # mu_1 x mu_2
    mid = [p * q for p in (c1_, c2_, c3_) for q in m4]  # mu_3 x mu_4
    right = [p * q for p in mid for q in m5]  # mu_3 x mu_4 x mu_5
    d_centres = np.multiply.outer(left, right).ravel() / total  # mu_j / D, rule order
    y = d_centres @ b  # (2,)
    resid = (b - y) * d_centres[:, None]  # (b_oj - y_o) mu_j / D, (243, 2)
    marg = _LABEL_INDICATOR @ resid  # (15, 2): S[3 i + l, o]
    g = marg.T[:, _MARGINAL_OF_BREAKPOINT] * np.array(cols).T  # (2, 7, 5)
    return Gradients(outputs=y[None], d_breakpoints=g[None], d_centres=d_centres[None])


def _gradients_batch(x: FloatArray, b: FloatArray, d: FloatArray) -> Gradients:
    """The vectorised gradient path for N rows (see :func:`gradients_raw`)."""
    n = d.shape[0]
    d_t = np.ascontiguousarray(d.T)  # (5, N)
    m = _memberships_t(x, d_t)  # (5, 3, N)
    s = m.sum(axis=1)  # (5, N)
    den = s.prod(axis=0)  # (N,)
    fires = den > 0.0
    safe_den = np.where(fires, den, 1.0)
    w = _outer_chain_t(m)  # (243, N)
    y = (b.T @ w) / safe_den  # (2, N)
    y[:, ~fires] = 0.0
    d_centres = w / safe_den
    d_centres[:, ~fires] = 0.0

    # d N_m / d mu_il: contract the centre tensor with the other four membership vectors.
    b_tensor = b.T.reshape((2,) + (3,) * GROUP_COUNT)  # (2, 3, 3, 3, 3, 3)
    safe_s = np.where(s > 0.0, s, 1.0)
    dy_dmu = np.empty((2, GROUP_COUNT, 3, n))
    for i in range(GROUP_COUNT):
        w_others = _outer_chain_t(np.delete(m, i, axis=0))  # (81, N)
        b_i = np.moveaxis(b_tensor, 1 + i, 1).reshape(6, -1)  # (2*3, 81)
        dn = (b_i @ w_others).reshape(2, 3, n)
        dy_dmu[:, i] = dn / safe_den - (y / safe_s[i])[:, None, :]
    dy_dmu[..., ~fires] = 0.0

    # d mu_il / d x_ri on the open linear pieces of eq. (2).
    inv = _inverse_widths(x)[:, :, None]
    xs = x[:, :, None]
    vn, nr, fr = m[:, 0], m[:, 1], m[:, 2]  # (5, N) each
    on_vn = (vn > 0.0) & (vn < 1.0)
    rising = (nr > 0.0) & (d_t <= xs[3]) & (d_t > xs[1])
    falling = (nr > 0.0) & (d_t > xs[3]) & (d_t < xs[5])
    on_fr = (fr > 0.0) & (fr < 1.0)
    g = np.empty((2, BREAKPOINT_COUNT, GROUP_COUNT, n))
    gv, gn, gf = dy_dmu[:, :, 0], dy_dmu[:, :, 1], dy_dmu[:, :, 2]  # (2, 5, N)
    g[:, 0] = gv * np.where(on_vn, vn * inv[0], 0.0)
    g[:, 2] = gv * np.where(on_vn, (1.0 - vn) * inv[0], 0.0)
    g[:, 1] = gn * np.where(rising, -(1.0 - nr) * inv[1], 0.0)
    g[:, 3] = gn * (np.where(rising, -nr * inv[1], 0.0) + np.where(falling, nr * inv[2], 0.0))
    g[:, 5] = gn * np.where(falling, (1.0 - nr) * inv[2], 0.0)
    g[:, 4] = gf * np.where(on_fr, -(1.0 - fr) * inv[3], 0.0)
    g[:, 6] = gf * np.where(on_fr, -fr * inv[3], 0.0)
    return Gradients(
        outputs=np.ascontiguousarray(y.T),
        d_breakpoints=np.ascontiguousarray(g.transpose(3, 0, 1, 2)),
        d_centres=np.ascontiguousarray(d_centres.T),
    )


def check_inputs(d: ArrayLike) -> tuple[FloatArray, bool]:
    """Validate inputs for inference: returns (d as (N, 5) float array, was_single).

    NaN and +/-inf are refused with an error naming the input (d1..d5) and, for a batch,
    the row: turning REP 117 readings into distances is the sensing layer's job.
    """
    arr = np.asarray(d, dtype=np.float64)
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != GROUP_COUNT:
        raise InputError(
            f"inputs must have shape ({GROUP_COUNT},) or (N, {GROUP_COUNT}), got "
            f"{np.asarray(d).shape}"
        )
    if not np.isfinite(arr).all():
        row, col = np.argwhere(~np.isfinite(arr))[0]
        where = f"input d{col + 1}" + ("" if single else f" of row {row}")
        raise InputError(f"{where} is {arr[row, col]}: inputs must be finite distances in metres")
    return arr, single


def coverage_gaps(x: ArrayLike) -> list[str]:
    """Describe distance intervals where one input has no set with positive membership."""
    xa = np.asarray(x, dtype=np.float64)
    gaps = []
    for i in range(GROUP_COUNT):
        _, x2, x3, _, x5, x6, _ = xa[:, i]
        if x3 <= x2:
            gaps.append(f"d{i + 1}: no set fires on [{x3:.4g}, {x2:.4g}] m (VN ends before NR)")
        if x6 <= x5:
            gaps.append(f"d{i + 1}: no set fires on [{x6:.4g}, {x5:.4g}] m (NR ends before FR)")
    return gaps


def paper_initial_breakpoints() -> FloatArray:
    """Table II breakpoints in metres, the same for all five inputs, shape (7, 5)."""
    col = np.array(PAPER_INITIAL_BREAKPOINTS_CM) / 100.0
    return np.repeat(col[:, None], GROUP_COUNT, axis=1)


def paper_initial_steering() -> FloatArray:
    """b_2j "covering (y2_min, y2_max) evenly" (§V-A): 243 evenly spaced values.

    Our reading: b_2j = y2_min + j (y2_max - y2_min) / 242 in rule order j = 0..242, so
    rule 0 (all VN) starts at -30° and rule 242 (all FR) at +30°.  The paper does not say
    how the centres are assigned to rules; any assignment is only a starting point that
    the supervised phase overwrites.
    """
    return np.linspace(Y2_MIN, Y2_MAX, RULE_COUNT)


def _frozen(a: ArrayLike, shape: tuple[int, ...], name: str) -> FloatArray:
    arr = np.array(a, dtype=np.float64)
    if arr.shape != shape:
        raise InputError(f"{name} must have shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class RuleBase:
    """A complete rule base: breakpoints (7, 5) m, speed and steering centres (243,) each.

    Immutable: learners build new instances with :meth:`replace`.  ``provenance`` is free-
    form JSON-able metadata saying how the rule base was made.
    """

    breakpoints: FloatArray
    speed: FloatArray
    steer: FloatArray
    provenance: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "breakpoints", _frozen(self.breakpoints, (BREAKPOINT_COUNT, GROUP_COUNT),
                                         "breakpoints")
        )
        object.__setattr__(self, "speed", _frozen(self.speed, (RULE_COUNT,), "speed"))
        object.__setattr__(self, "steer", _frozen(self.steer, (RULE_COUNT,), "steer"))
        centres = np.stack([self.speed, self.steer], axis=1)
        centres.setflags(write=False)
        object.__setattr__(self, "_centres", centres)
        object.__setattr__(self, "_scalar", _ScalarModel(self.breakpoints, centres))

    @property
    def centres(self) -> FloatArray:
        """Speed and steering centres as one (243, 2) array (read-only)."""
        return self._centres  # type: ignore[attr-defined]

    def replace(self, **changes: Any) -> RuleBase:
        """A copy with some of breakpoints/speed/steer/provenance replaced."""
        values: dict[str, Any] = {
            "breakpoints": self.breakpoints,
            "speed": self.speed,
            "steer": self.steer,
            "provenance": dict(self.provenance),
        }
        values.update(changes)
        return RuleBase(**values)

    def infer(self, d: ArrayLike) -> FloatArray:
        """Outputs (speed m/s, steer rad) for d (5,) -> (2,) or (N, 5) -> (N, 2), metres."""
        if isinstance(d, (list, tuple, np.ndarray)) and np.ndim(d) == 1 and len(d) == GROUP_COUNT:
            values = d.tolist() if isinstance(d, np.ndarray) else [float(v) for v in d]
            if all(math.isfinite(v) for v in values):
                return self._scalar.infer(values)  # type: ignore[attr-defined]
        arr, single = check_inputs(d)
        y = infer_raw(self.breakpoints, self.centres, arr)
        return y[0] if single else y

    def firing_strengths(self, d: ArrayLike) -> FloatArray:
        """mu_j of eq. (4): (243,) for one input, (N, 243) for a batch."""
        arr, single = check_inputs(d)
        w = firing_strengths(self.breakpoints, arr)
        return w[0] if single else w

    def memberships(self, d: ArrayLike) -> FloatArray:
        """Membership degrees (5, 3) or (N, 5, 3): per input, VN, NR, FR."""
        arr, single = check_inputs(d)
        m = memberships(self.breakpoints, arr)
        return m[0] if single else m

    def gradients(self, d: ArrayLike) -> Gradients:
        """Analytic gradients; always batched arrays (N >= 1), even for one input (5,).

        One input goes through the fast :func:`gradients_one` path.
        """
        arr, _ = check_inputs(d)
        return gradients_raw(self.breakpoints, self.centres, arr)


def paper_initial() -> RuleBase:
    """The paper's starting point: Table II breakpoints, b_1j = 0.15 m/s, even b_2j."""
    return RuleBase(
        breakpoints=paper_initial_breakpoints(),
        speed=np.full(RULE_COUNT, SUPERVISED_SPEED),
        steer=paper_initial_steering(),
        provenance={
            "made_by": "fuzzy_avoid.rulebase.paper_initial",
            "description": "Table II breakpoints; b_1j = 0.15 m/s; b_2j evenly over "
            "[-0.5236, 0.5236] rad in rule order",
        },
    )


__all__ = [
    "RULE_LABELS",
    "X_MAX",
    "X_MIN",
    "Gradients",
    "RuleBase",
    "ScalarInputs",
    "check_inputs",
    "coverage_gaps",
    "firing_strengths",
    "gradients_one",
    "gradients_raw",
    "infer_raw",
    "memberships",
    "paper_initial",
    "paper_initial_breakpoints",
    "paper_initial_steering",
    "rule_index",
    "rule_label_text",
    "scalar_memberships",
]
