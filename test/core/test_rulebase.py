"""The fuzzy system core (fuzzy_avoid.core.rulebase) against literal, naive implementations.

The references here are written straight from the paper (eqs. 2-4) with Python loops over
the 243 rules and the printed piecewise cases, independent of the tensor-product code.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from fuzzy_avoid.core import gradients, inference
from fuzzy_avoid.core import rulebase as R  # noqa: N812  (short alias for a heavily used module)
from fuzzy_avoid.core.constants import RULE_COUNT, SUPERVISED_SPEED, X_MAX, X_MIN, Y2_MAX, Y2_MIN

# ----------------------------------------------------------------------------- references


def naive_membership(xcol: np.ndarray, d: float) -> tuple[float, float, float]:
    """Eq. (2) as printed, for one input (xcol = x_1i .. x_7i, non-degenerate widths)."""
    x1, x2, x3, x4, x5, x6, x7 = (float(v) for v in xcol)
    if d < x1:
        vn = 1.0
    elif d <= x3:
        vn = (x3 - d) / (x3 - x1)
    else:
        vn = 0.0
    if x2 <= d <= x4:
        nr = (d - x2) / (x4 - x2)
    elif x4 < d <= x6:
        nr = (x6 - d) / (x6 - x4)
    else:
        nr = 0.0
    if x5 <= d <= x7:
        fr = (d - x5) / (x7 - x5)
    elif d > x7:
        fr = 1.0
    else:
        fr = 0.0
    return vn, nr, fr


def naive_labels(j: int) -> tuple[int, ...]:
    """Labels of rule j from j = 81 l1 + 27 l2 + 9 l3 + 3 l4 + l5 (docs/design.md)."""
    out = []
    for weight in (81, 27, 9, 3, 1):
        out.append(j // weight)
        j %= weight
    return tuple(out)


def naive_firing(x: np.ndarray, d: np.ndarray) -> list[float]:
    """Eq. (4): the product of five memberships, rule by rule."""
    mus = [naive_membership(x[:, i], float(d[i])) for i in range(5)]
    out = []
    for j in range(RULE_COUNT):
        w = 1.0
        for i, label in enumerate(naive_labels(j)):
            w *= mus[i][label]
        out.append(w)
    return out


def naive_infer(x: np.ndarray, speed: np.ndarray, steer: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Eq. (3) with a loop over the 243 rules; (0, 0) when no rule fires."""
    w = naive_firing(x, d)
    total = sum(w)
    if total <= 0.0:
        return np.zeros(2)
    y1 = sum(wj * float(bj) for wj, bj in zip(w, speed, strict=True)) / total
    y2 = sum(wj * float(bj) for wj, bj in zip(w, steer, strict=True)) / total
    return np.array([y1, y2])


# ----------------------------------------------------------------------------- helpers


def random_breakpoints(rng: np.random.Generator, min_width: float = 0.05) -> np.ndarray:
    """Valid breakpoints (ordering and bounds) with every ramp at least ``min_width`` wide."""
    x = np.empty((7, 5))
    for i in range(5):
        while True:
            x1, x3 = np.sort(rng.uniform(X_MIN, X_MAX, 2))
            x2, x4, x6 = np.sort(rng.uniform(X_MIN, X_MAX, 3))
            x5, x7 = np.sort(rng.uniform(X_MIN, X_MAX, 2))
            widths = (x3 - x1, x4 - x2, x6 - x4, x7 - x5)
            if min(widths) >= min_width:
                break
        x[:, i] = (x1, x2, x3, x4, x5, x6, x7)
    return x


def covering_breakpoints(rng: np.random.Generator) -> np.ndarray:
    """Valid breakpoints without coverage gaps (x2 < x3, x5 < x6), like a trained base."""
    x = np.empty((7, 5))
    for i in range(5):
        v = np.sort(rng.uniform(X_MIN, X_MAX, 7))
        while np.min(np.diff(v)) < 0.02:
            v = np.sort(rng.uniform(X_MIN, X_MAX, 7))
        # order x1 < x2 < x3 < x4 < x5 < x6 < x7 satisfies eq. (2) and leaves no gap
        x[:, i] = v
    return x


def random_rulebase(rng: np.random.Generator, covering: bool = True) -> R.RuleBase:
    x = covering_breakpoints(rng) if covering else random_breakpoints(rng)
    return R.RuleBase(
        breakpoints=x,
        speed=rng.uniform(0.0, 0.5, RULE_COUNT),
        steer=rng.uniform(-1.0, 1.0, RULE_COUNT),
        provenance={"made_by": "test"},
    )


def inputs_with_tails(rng: np.random.Generator, n: int) -> np.ndarray:
    """Distances over and beyond [x_min, x_max], including below x1 and above x7."""
    return rng.uniform(-0.5, 3.5, (n, 5))


# ----------------------------------------------------------------------------- eq. (2)


def test_memberships_hand_values_on_paper_initial() -> None:
    rb = R.paper_initial()  # x1 = x2 = 0.4, x3 = x4 = x5 = 1.2, x6 = x7 = 2.0 (metres)
    cases = {
        -3.0: (1.0, 0.0, 0.0),  # far below x1: the VN tail
        0.35: (1.0, 0.0, 0.0),
        0.4: (1.0, 0.0, 0.0),
        0.8: (0.5, 0.5, 0.0),
        1.2: (0.0, 1.0, 0.0),
        1.6: (0.0, 0.5, 0.5),
        2.0: (0.0, 0.0, 1.0),
        2.1: (0.0, 0.0, 1.0),  # above x7: the FR tail
        50.0: (0.0, 0.0, 1.0),
    }
    for d, expected in cases.items():
        m = rb.memberships([d] * 5)
        assert m.shape == (5, 3)
        for i in range(5):
            assert m[i].tolist() == pytest.approx(expected, abs=1e-15), (d, i)


@pytest.mark.parametrize("seed", range(4))
def test_memberships_match_eq2_including_tails(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x = random_breakpoints(rng)
    d = inputs_with_tails(rng, 200)
    d = np.vstack([d, x])  # and exactly on the breakpoints: row r puts every d_i on x_ri
    got = R.memberships(x, d)
    assert got.shape == (len(d), 5, 3)
    for n in range(len(d)):
        for i in range(5):
            assert got[n, i].tolist() == pytest.approx(
                naive_membership(x[:, i], float(d[n, i])), abs=1e-12
            ), (n, i)


def test_degenerate_ramp_is_a_step() -> None:
    x = R.paper_initial_breakpoints()
    x[0, 0] = x[2, 0] = 0.9  # x1 = x3: VN of d1 drops from 1 to 0 at 0.9 m
    m = R.memberships(x, np.array([[0.9 - 1e-6, 1, 1, 1, 1], [0.9, 1, 1, 1, 1]]))
    assert m[0, 0, 0] == 1.0
    assert m[1, 0, 0] == 0.0


# ------------------------------------------------------------------ eq. (4) and rule order


def test_rule_ordering_matches_design() -> None:
    for j in range(RULE_COUNT):
        assert tuple(R.RULE_LABELS[j]) == naive_labels(j)
        assert R.rule_index(R.RULE_LABELS[j]) == j
    assert R.rule_index(("VN", "VN", "FR", "FR", "NR")) == 0 * 81 + 0 * 27 + 2 * 9 + 2 * 3 + 1
    assert R.rule_label_text(25) == "VN VN FR FR NR"
    assert R.rule_label_text(0) == "VN VN VN VN VN"
    assert R.rule_label_text(242) == "FR FR FR FR FR"
    assert R.rule_index(["NR", "VN", "VN", "VN", "VN"]) == 81
    with pytest.raises(ValueError, match="5 labels"):
        R.rule_index(("VN", "NR"))
    with pytest.raises(ValueError, match="labels must be"):
        R.rule_index(("VN", "NR", "XX", "FR", "FR"))


def test_pure_inputs_fire_exactly_their_rule() -> None:
    """Each input fully inside one set: only rule 81 l1 + ... + l5 fires, and infer gives
    exactly its centres -- pins the rule order end to end."""
    rng = np.random.default_rng(7)
    col = np.array([0.5, 0.5, 1.0, 1.0, 1.0, 2.0, 2.0])  # binary fractions: exact arithmetic
    rb = R.RuleBase(
        breakpoints=np.repeat(col[:, None], 5, axis=1),
        speed=rng.uniform(0.0, 0.5, RULE_COUNT),
        steer=rng.uniform(-1.0, 1.0, RULE_COUNT),
    )
    pure = np.array([0.375, 1.0, 2.125])  # VN, NR, FR with membership exactly 1
    d = pure[np.array([naive_labels(j) for j in range(RULE_COUNT)])]
    w = rb.firing_strengths(d)
    assert np.array_equal(w, np.eye(RULE_COUNT))
    y = rb.infer(d)
    assert np.array_equal(y[:, 0], rb.speed)
    assert np.array_equal(y[:, 1], rb.steer)
    for j in (0, 25, 100, 242):  # the single-input path too
        assert rb.infer(d[j]).tolist() == [rb.speed[j], rb.steer[j]]


@pytest.mark.parametrize("seed", range(3))
def test_firing_strengths_match_naive_product(seed: int) -> None:
    rng = np.random.default_rng(10 + seed)
    x = random_breakpoints(rng)
    d = inputs_with_tails(rng, 25)
    w = R.firing_strengths(x, d)
    assert w.shape == (25, RULE_COUNT)
    for n in range(len(d)):
        assert w[n] == pytest.approx(naive_firing(x, d[n]), abs=1e-14)
    # the tensor-product identity the implementation relies on
    m = R.memberships(x, d)
    assert w.sum(axis=1) == pytest.approx(m.sum(axis=2).prod(axis=1), rel=1e-13, abs=1e-300)


# ----------------------------------------------------------------------------- eq. (3)


@pytest.mark.parametrize("covering", [True, False])
def test_infer_single_and_batch_match_naive(covering: bool) -> None:
    rng = np.random.default_rng(21 if covering else 22)
    rb = random_rulebase(rng, covering=covering)
    d = inputs_with_tails(rng, 60)
    batch = rb.infer(d)
    assert batch.shape == (60, 2)
    for n in range(len(d)):
        ref = naive_infer(rb.breakpoints, rb.speed, rb.steer, d[n])
        assert batch[n] == pytest.approx(ref, abs=1e-13), n
        single = rb.infer(d[n])
        assert single.shape == (2,)
        assert single == pytest.approx(ref, abs=1e-13), n
        assert rb.infer(d[n].tolist()) == pytest.approx(ref, abs=1e-13)
        assert rb.infer(tuple(d[n])) == pytest.approx(ref, abs=1e-13)


def _vectorised_reference(rb: R.RuleBase, d: np.ndarray) -> np.ndarray:
    """eq. (2) by np.where cases, eq. (4) by an explicit 5-way outer product."""
    x = rb.breakpoints
    x1, x2, x3, x4, x5, x6, x7 = (x[r][None, :] for r in range(7))
    vn = np.where(d < x1, 1.0, np.where(d <= x3, (x3 - d) / (x3 - x1), 0.0))
    nr = np.where((x2 <= d) & (d <= x4), (d - x2) / (x4 - x2),
                  np.where((x4 < d) & (d <= x6), (x6 - d) / (x6 - x4), 0.0))
    fr = np.where(d > x7, 1.0, np.where(d >= x5, (d - x5) / (x7 - x5), 0.0))
    m = np.stack([vn, nr, fr], axis=2)  # (N, 5, 3)
    w = np.einsum("na,nb,nc,nd,ne->nabcde", *(m[:, i] for i in range(5))).reshape(-1, 243)
    total = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        y = (w @ rb.centres) / total[:, None]
    y[total <= 0] = 0.0
    return y


def test_large_batch_crosses_blocks() -> None:
    """More rows than one internal block (and a ragged last block) give the same results."""
    rng = np.random.default_rng(5)
    rb = random_rulebase(rng, covering=False)
    n = 2 * inference._BLOCK + 17
    d = inputs_with_tails(rng, n)
    y = rb.infer(d)
    assert y.shape == (n, 2)
    assert np.abs(y - _vectorised_reference(rb, d)).max() < 1e-13
    # rows are independent of their neighbours and of the block they fall in
    for k in (0, inference._BLOCK - 1, inference._BLOCK, n - 1):
        assert np.abs(rb.infer(d[k]) - y[k]).max() < 1e-14
    assert rb.infer(np.empty((0, 5))).shape == (0, 2)


def test_no_rule_fires_gives_stop_straight() -> None:
    x = R.paper_initial_breakpoints()
    x[2, 1], x[1, 1] = 0.6, 0.9  # d2: VN ends at 0.6, NR starts at 0.9 -> a gap
    rb = R.paper_initial().replace(breakpoints=x)
    assert R.coverage_gaps(rb.breakpoints) == [
        "d2: no set fires on [0.6, 0.9] m (VN ends before NR)"
    ]
    assert rb.infer([1.0, 0.75, 1.0, 1.0, 1.0]).tolist() == [0.0, 0.0]
    y = rb.infer(np.array([[1.0, 0.75, 1.0, 1.0, 1.0], [1.0, 0.5, 1.0, 1.0, 1.0]]))
    assert y[0].tolist() == [0.0, 0.0]
    assert y[1] == pytest.approx(naive_infer(rb.breakpoints, rb.speed, rb.steer, np.array(
        [1.0, 0.5, 1.0, 1.0, 1.0])), abs=1e-14)
    assert R.coverage_gaps(R.paper_initial_breakpoints()) == []


# ----------------------------------------------------------------------------- input checks


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_refused_naming_it(bad: float) -> None:
    rb = R.paper_initial()
    single = [1.0, bad, 1.0, 1.0, 1.0]
    calls: list[Callable[[object], object]] = [
        rb.infer, rb.firing_strengths, rb.memberships, rb.gradients,
    ]
    for call in calls:
        with pytest.raises(ValueError, match=r"input d2 is"):
            call(single)
        with pytest.raises(ValueError, match=r"input d2 is"):
            call(np.array(single))
    batch = np.ones((3, 5))
    batch[2, 4] = bad
    with pytest.raises(ValueError, match=r"input d5 of row 2"):
        rb.infer(batch)
    with pytest.raises(ValueError, match=r"input d2 is"):
        R.gradients_one(rb.breakpoints, rb.centres, np.array(single))


def test_bad_shapes_are_refused() -> None:
    rb = R.paper_initial()
    with pytest.raises(ValueError, match="shape"):
        rb.infer([1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="shape"):
        rb.infer(np.ones((2, 4)))
    with pytest.raises(ValueError, match="breakpoints must have shape"):
        R.RuleBase(breakpoints=np.ones((5, 7)), speed=rb.speed, steer=rb.steer)
    with pytest.raises(ValueError, match="speed must have shape"):
        rb.replace(speed=np.ones(242))
    with pytest.raises(ValueError, match="gradients_one takes 5"):
        R.gradients_one(rb.breakpoints, rb.centres, [1.0, 2.0])


# ----------------------------------------------------------------------------- the RuleBase type


def test_paper_initial_is_table_ii_in_metres() -> None:
    rb = R.paper_initial()
    assert rb.breakpoints[:, 3].tolist() == pytest.approx([0.4, 0.4, 1.2, 1.2, 1.2, 2.0, 2.0])
    assert np.all(rb.breakpoints == rb.breakpoints[:, :1])
    assert np.all(rb.speed == SUPERVISED_SPEED)
    assert rb.steer[0] == Y2_MIN and rb.steer[-1] == Y2_MAX
    assert np.allclose(np.diff(rb.steer), (Y2_MAX - Y2_MIN) / 242)
    assert rb.provenance["made_by"] == "fuzzy_avoid.core.rulebase.paper_initial"


def test_rulebase_is_immutable_and_replace_copies() -> None:
    rb = R.paper_initial()
    with pytest.raises(ValueError):
        rb.speed[0] = 1.0  # read-only array
    with pytest.raises(AttributeError):
        rb.speed = np.zeros(RULE_COUNT)  # type: ignore[misc]
    new = rb.replace(speed=np.zeros(RULE_COUNT))
    assert new.speed.sum() == 0.0 and rb.speed[0] == SUPERVISED_SPEED
    assert new.provenance == rb.provenance and new.provenance is not rb.provenance
    assert rb.centres.shape == (RULE_COUNT, 2)
    assert np.array_equal(rb.centres[:, 1], rb.steer)


def test_paper_test_pair_gives_in_range_outputs() -> None:
    """d¹ of §V-A through paper_initial: a finite, in-range output (a smoke check of units)."""
    rb = R.paper_initial()
    y = rb.infer([0.437, 0.437, 1.562, 1.562, 0.762])
    assert y[0] == pytest.approx(SUPERVISED_SPEED)
    assert Y2_MIN <= y[1] <= Y2_MAX


# ----------------------------------------------------------------------------- gradients


H = 1e-6  # finite-difference step (metres / output units)


def _fd_check(rb: R.RuleBase, d: np.ndarray, grads: R.Gradients, row: int) -> int:
    """Central finite differences of both outputs vs the analytic gradients at d (5,).

    The forward function is infer_raw (checked against the naive loop above).  Central
    differences carry ~1e-10 of rounding and truncation error here, so the relative
    criterion (<= 1e-6) applies to entries of magnitude >= 1e-3; smaller ones must agree
    to 1e-9 absolute.  Returns how many entries met the relative criterion.
    """
    x0, b0 = rb.breakpoints.copy(), rb.centres.copy()

    def out(x: np.ndarray, b: np.ndarray) -> np.ndarray:
        return R.infer_raw(x, b, d[None])[0]

    checked = 0

    def check(analytic: float, numeric: float) -> None:
        nonlocal checked
        if max(abs(analytic), abs(numeric)) >= 1e-3:
            assert abs(analytic - numeric) <= 1e-6 * max(abs(analytic), abs(numeric))
            checked += 1
        else:
            assert abs(analytic - numeric) <= 1e-9

    for r in range(7):
        for i in range(5):
            xp, xm = x0.copy(), x0.copy()
            xp[r, i] += H
            xm[r, i] -= H
            fd = (out(xp, b0) - out(xm, b0)) / (2 * H)
            for o in range(2):
                check(grads.d_breakpoints[row, o, r, i], fd[o])
    for j in range(RULE_COUNT):
        for o in range(2):
            bp, bm = b0.copy(), b0.copy()
            bp[j, o] += H
            bm[j, o] -= H
            fd = (out(x0, bp) - out(x0, bm)) / (2 * H)
            check(grads.d_centres[row, j], fd[o])
            assert abs(fd[1 - o]) < 1e-9  # y_1 does not depend on b_2j and vice versa
    return checked


def _overlap_inputs(rng: np.random.Generator, x: np.ndarray, n: int) -> np.ndarray:
    """Inputs where each d_i lies where two sets overlap (VN-NR on (x2, x3) or NR-FR on
    (x5, x6)), >= 1 mm from any kink, for breakpoints from covering_breakpoints."""
    rows = []
    while len(rows) < n:
        vn_nr = rng.uniform(x[1], x[2])
        nr_fr = rng.uniform(x[4], x[5])
        d = np.where(rng.random(5) < 0.5, vn_nr, nr_fr)
        if np.min(np.abs(x - d[None, :])) > 1e-3:
            rows.append(d)
    return np.array(rows)


@pytest.mark.parametrize("seed", range(3))
def test_gradients_match_central_finite_differences(seed: int) -> None:
    rng = np.random.default_rng(30 + seed)
    rb = random_rulebase(rng, covering=True)
    d = _overlap_inputs(rng, rb.breakpoints, 3)
    # one input in each tail as well (VN = 1 below x1, FR = 1 above x7): flat there
    d[2, 0] = rb.breakpoints[0, 0] - 0.05
    d[2, 4] = rb.breakpoints[6, 4] + 0.05
    batch = rb.gradients(d)
    assert batch.d_breakpoints.shape == (3, 2, 7, 5)
    assert batch.d_centres.shape == (3, RULE_COUNT)
    assert batch.outputs == pytest.approx(rb.infer(d), abs=1e-14)
    for row in range(3):
        assert _fd_check(rb, d[row], batch, row) >= 20
        one = R.gradients_one(rb.breakpoints, rb.centres, d[row])
        assert _fd_check(rb, d[row], one, 0) >= 20
    assert not np.any(batch.d_breakpoints[2, :, :, 0])  # d1 in the VN tail: flat
    assert not np.any(batch.d_breakpoints[2, :, :, 4])  # d5 in the FR tail: flat
    # inside an overlap exactly the four breakpoints of the two sloped sets matter
    assert (np.count_nonzero(batch.d_breakpoints[0], axis=1) == 4).all()


def test_gradients_on_paper_initial_test_pair() -> None:
    rb = R.paper_initial()
    d = np.array([0.437, 0.437, 1.562, 1.562, 0.762])
    assert _fd_check(rb, d, rb.gradients(d), 0) >= 20


def _assert_same_gradients(a: R.Gradients, b: R.Gradients, tol: float = 1e-12) -> None:
    for name in ("outputs", "d_breakpoints", "d_centres"):
        ga, gb = getattr(a, name), getattr(b, name)
        assert ga.shape == gb.shape, name
        scale = max(1.0, float(np.abs(gb).max()))
        assert np.abs(ga - gb).max() <= tol * scale, name


def test_single_sample_path_equals_batch_path() -> None:
    rng = np.random.default_rng(40)
    cases: list[tuple[R.RuleBase, np.ndarray]] = []
    for k in range(6):
        rb = random_rulebase(rng, covering=k % 2 == 0)
        for d in inputs_with_tails(rng, 40):
            cases.append((rb, d))
        for r in range(7):  # exactly on breakpoints: the one-sided cases
            cases.append((rb, rb.breakpoints[r].copy()))
    # degenerate ramps (x1 = x3, x2 = x4, x4 = x6, x5 = x7) and a coverage gap
    x = R.paper_initial_breakpoints()
    x[0, 0] = x[2, 0] = 0.9
    x[1, 1] = x[3, 1] = 0.7
    x[3, 2] = x[5, 2] = 1.5
    x[4, 3] = x[6, 3] = 1.7
    x[2, 4], x[1, 4] = 0.6, 0.9
    rb = R.paper_initial().replace(breakpoints=x, speed=rng.uniform(0, 0.5, RULE_COUNT))
    for d in rng.uniform(0.3, 2.3, (60, 5)):
        cases.append((rb, d))
    cases.append((rb, np.array([0.9, 0.7, 1.5, 1.7, 0.75])))  # in the gap: nothing fires
    fired = 0
    for rb, d in cases:
        one = R.gradients_one(rb.breakpoints, rb.centres, d)
        batch = gradients._gradients_batch(rb.breakpoints, rb.centres, d[None])
        _assert_same_gradients(one, batch)
        fired += bool(np.any(one.d_centres))
    assert 0 < fired < len(cases)  # both the firing and the no-firing branch were checked
    # gradients_raw and RuleBase.gradients take the fast branch for N = 1
    rb, d = cases[3]
    _assert_same_gradients(R.gradients_raw(rb.breakpoints, rb.centres, d[None]),
                           gradients._gradients_batch(rb.breakpoints, rb.centres, d[None]), 0.0)
    _assert_same_gradients(rb.gradients(d), R.gradients_one(rb.breakpoints, rb.centres, d), 0.0)


def test_no_firing_gives_zero_gradients() -> None:
    x = R.paper_initial_breakpoints()
    x[2, 0], x[1, 0] = 0.6, 0.9
    rb = R.paper_initial().replace(breakpoints=x)
    d = np.array([[0.75, 1, 1, 1, 1], [0.75, 2, 2, 2, 2]])
    for g in (rb.gradients(d), rb.gradients(d[0])):
        assert not np.any(g.outputs)
        assert not np.any(g.d_breakpoints)
        assert not np.any(g.d_centres)


def test_single_input_inference_equals_batch() -> None:
    rng = np.random.default_rng(50)
    rb = random_rulebase(rng, covering=False)
    d = inputs_with_tails(rng, 300)
    batch = rb.infer(d)
    single = np.array([rb.infer(row) for row in d])
    assert np.abs(single - batch).max() < 1e-14
