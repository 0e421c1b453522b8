"""Inference of the paper's fuzzy system (§II-C, eqs. 2-4) on raw arrays: the kernels.

Eq. (2) has one array kernel (:func:`_membership_ramps`) and one scalar kernel
(:func:`scalar_memberships`, for single inputs, where numpy's per-call overhead dominates);
eq. (4)'s firing strengths are the outer product of the five membership vectors, and
eq. (3)'s height defuzzification is a tensor contraction -- nothing loops over the 243
rules.  Conventions (breakpoint and rule order) are :mod:`fuzzy_avoid.core.rulebase`'s.
When no rule fires the output is (0, 0).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzy_avoid.core.constants import GROUP_COUNT, LABELS, RULE_COUNT
from fuzzy_avoid.errors import InputError

FloatArray = NDArray[np.float64]

#: Ramps narrower than this (1 nm) are treated as this wide, so a degenerate set is a step.
MIN_WIDTH = 1e-9
#: Rows per block in batch inference, so that the (27, rows) intermediates stay in cache
#: (bench/bench_inference.py measures the choice).
_BLOCK = 8192

#: Labels of every rule, shape (243, 5), values 0 (VN), 1 (NR), 2 (FR).
RULE_LABELS: NDArray[np.intp] = np.array(
    np.unravel_index(np.arange(RULE_COUNT), (3,) * GROUP_COUNT)
).T.copy()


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


__all__ = ["MIN_WIDTH", "RULE_LABELS", "ScalarInputs", "firing_strengths", "infer_raw",
           "memberships", "rule_index", "rule_label_text", "scalar_memberships"]
