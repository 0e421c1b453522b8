"""The vectorised learner against a plain per-rule Python transcription of eqs. (8)-(18).

The reference below is written from the paper line by line, with loops over the 243 rules
and no numpy tricks, so a slip in the vectorised code (an axis, an order of updates) shows
up as a mismatch over a long random run with collisions and the SPG.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_avoid.core.reinforcement import ReinforcementLearner, RLParams
from fuzzy_avoid.core.rulebase import paper_initial


class LoopLearner:
    def __init__(self, speed: list[float], steer: list[float], x: np.ndarray,
                 params: RLParams, v0: np.ndarray) -> None:
        self.p = params
        self.x = x
        self.base = [list(speed), list(steer)]  # eq. 17: b_m = the initial centres
        self.v = [list(map(float, v0[m])) for m in range(2)]
        self.w = [[0.0] * 243 for _ in range(2)]
        self.e = [[0.0] * 243 for _ in range(2)]
        self.mubar = [0.0] * 243
        self.p_prev = [0.0, 0.0]

    def memberships(self, d: list[float]) -> list[tuple[float, float, float]]:
        out = []
        for i in range(5):
            x1, x2, x3, x4, x5, x6, x7 = (float(v) for v in self.x[:, i])
            di = d[i]
            vn = 1.0 if di <= x1 else (0.0 if di >= x3 else (x3 - di) / (x3 - x1))
            if di <= x2 or di >= x6:
                nr = 0.0
            elif di <= x4:
                nr = (di - x2) / (x4 - x2)
            else:
                nr = (x6 - di) / (x6 - x4)
            fr = 0.0 if di <= x5 else (1.0 if di >= x7 else (di - x5) / (x7 - x5))
            out.append((vn, nr, fr))
        return out

    def step(self, d: list[float], collided: bool, z: tuple[float, float]) -> list[float]:
        p = self.p
        m = self.memberships(d)
        mu = []
        for j in range(243):
            labels = [(j // 3 ** (4 - i)) % 3 for i in range(5)]
            prod = 1.0
            for i, lab in enumerate(labels):
                prod *= m[i][lab]
            mu.append(prod)
        fail = collided or min(d) < p.danger_distance
        r = -1.0 if fail else 0.05
        applied = [0.0, 0.0]
        pred = [0.0, 0.0]
        rhat = [0.0, 0.0]
        ys = [0.0, 0.0]
        lo, hi = [0.0, -math.radians(30)], [p.v_max, math.radians(30)]
        for o in range(2):
            s = sum(self.v[o][j] * mu[j] for j in range(243))
            pred[o] = 2.0 / (1.0 + math.exp(p.xi * s)) - 1.0
            target = 0.0 if collided else pred[o]
            rhat[o] = r + p.gamma * target - self.p_prev[o]
            f = (p.f1, p.f2)[o]
            big = max(abs(w) for w in self.w[o])
            b = []
            for j in range(243):
                den = p.k * big + abs(self.w[o][j])
                c = self.base[o][j] + (self.w[o][j] * f / den if den > 0 else 0.0)
                lo_b, hi_b = ((0.0, 0.5), (-math.pi / 3, math.pi / 3))[o]  # the universe
                b.append(min(max(c, lo_b), hi_b))
            y = sum(mu[j] * b[j] for j in range(243)) / sum(mu)
            ys[o] = y
            a = (p.a1, p.a2)[o]
            g = math.exp(-p.psi * rhat[o])
            sigma = a * (g - float(p.tau)) if g > p.tau else 0.0
            applied[o] = min(max(y + sigma * z[o], lo[o]), hi[o])
        for o in range(2):
            for j in range(243):
                self.w[o][j] += p.alpha * rhat[o] * self.e[o][j]
                self.v[o][j] += -p.beta * rhat[o] * self.mubar[j]
        if collided:
            self.e = [[0.0] * 243 for _ in range(2)]
            self.mubar = [0.0] * 243
        for o in range(2):
            act = applied[o] if p.eligibility == "printed" else applied[o] - ys[o]
            for j in range(243):
                self.e[o][j] = p.delta * self.e[o][j] + (1 - p.delta) * act * mu[j]
        for j in range(243):
            self.mubar[j] = p.lam * self.mubar[j] + (1 - p.lam) * mu[j]
        self.p_prev = pred
        return applied


@pytest.mark.parametrize("eligibility", ["printed", "perturbation"])
def test_vectorised_learner_matches_the_loop_transcription(eligibility: str) -> None:
    params = RLParams(eligibility=eligibility, tau=0.2)  # type: ignore[arg-type]
    # speed centres that differ from rule to rule, so eq. (17)'s speed base is exercised
    init = paper_initial().replace(speed=np.linspace(0.05, 0.275, 243))
    lrn = ReinforcementLearner(init, 1, params, seed=9)
    # the loop reference draws its noise from a twin of the learner's RNG stream
    twin = np.random.default_rng(9)
    v0 = twin.uniform(-params.v_init, params.v_init, size=(1, 2, 243))[0]
    np.testing.assert_array_equal(v0, lrn.state.v[0])
    ref = LoopLearner(list(init.speed), list(init.steer), np.array(init.breakpoints), params,
                      v0)
    rng = np.random.default_rng(1)
    for t in range(150):
        d = rng.uniform(0.3, 2.3, size=5)
        hit = bool(rng.random() < 0.06) and t > 0
        z = twin.standard_normal((1, 2))[0]
        got = lrn.step(d, [hit])
        want = ref.step(d.tolist(), hit, (float(z[0]), float(z[1])))
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12, err_msg=f"step {t}")
    np.testing.assert_allclose(lrn.state.w[0], np.array(ref.w), rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(lrn.state.v[0], np.array(ref.v), rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(lrn.state.e[0], np.array(ref.e), rtol=1e-8, atol=1e-12)
