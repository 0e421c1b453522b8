"""Analytic gradients of the fuzzy system's outputs (eq. 3) w.r.t. breakpoints and centres.

The paper omits them ("can be derived by chain rule"); the supervised learners (eqs. 6-7)
need d y_2 / d x_ri and d y_2 / d b_2j.  Two paths compute the same values: a vectorised
one for batches and a scalar one for the on-line learner's single pairs.  Both are checked
against central differences in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import BREAKPOINT_COUNT, GROUP_COUNT, RULE_COUNT
from fuzzy_avoid.core.inference import (
    MIN_WIDTH,
    RULE_LABELS,
    _inverse_widths,
    _memberships_t,
    _outer_chain_t,
    scalar_memberships,
)
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]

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
    computes the same values (to rounding) without numpy's per-call overhead
    (bench/bench_inference.py measures both paths).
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


__all__ = ["Gradients", "gradients_one", "gradients_raw"]
