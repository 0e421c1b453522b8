"""FLL export: our own reader gets the rule base back; fuzzylite computes what infer() does."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.constants import RULE_COUNT, X_MAX, X_MIN
from fuzzy_avoid.core.rulebase import MIN_WIDTH, RuleBase, paper_initial, paper_initial_breakpoints
from fuzzy_avoid.files import fll

fl = pytest.importorskip("fuzzylite", reason="pyfuzzylite is a dev extra: pip install -e .[dev]")


def random_rulebase(rng: np.random.Generator) -> RuleBase:
    x = np.empty((7, 5))
    for i in range(5):
        while True:
            x1, x3 = np.sort(rng.uniform(X_MIN, X_MAX, 2))
            x2, x4, x6 = np.sort(rng.uniform(X_MIN, X_MAX, 3))
            x5, x7 = np.sort(rng.uniform(X_MIN, X_MAX, 2))
            if min(x3 - x1, x4 - x2, x6 - x4, x7 - x5) > 0.01:
                break
        x[:, i] = (x1, x2, x3, x4, x5, x6, x7)
    return RuleBase(x, rng.uniform(0.0, 0.5, RULE_COUNT), rng.uniform(-1.0, 1.0, RULE_COUNT),
                    provenance={"made_by": "test_fll", "note": "a # in text", "k": [1, 2]})


def gap_rulebase(rng: np.random.Generator) -> RuleBase:
    """Degenerate ramps (x1 = x3, x2 = x4, x4 = x6, x5 = x7) and a coverage gap on d5."""
    x = paper_initial_breakpoints()
    x[0, 0] = x[2, 0] = 0.9
    x[1, 1] = x[3, 1] = 0.7
    x[3, 2] = x[5, 2] = 1.5
    x[4, 3] = x[6, 3] = 1.7
    x[2, 4], x[1, 4] = 0.6, 0.9
    return paper_initial().replace(breakpoints=x, speed=rng.uniform(0, 0.5, RULE_COUNT),
                                   steer=rng.uniform(-1, 1, RULE_COUNT))


def fuzzylite_outputs(text: str, d: np.ndarray, lock_range: bool = False) -> np.ndarray:
    engine = fl.FllImporter().from_string(text)
    errors: list[str] = []
    assert engine.is_ready(errors), errors
    for v in engine.input_variables:
        v.lock_range = lock_range
    for i, name in enumerate(fll.INPUT_NAMES):
        engine.input_variable(name).value = d[:, i]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no 0/0 or other numpy warnings inside fuzzylite
        engine.process()
    return np.stack([np.atleast_1d(engine.output_variable(n).value)
                     for n in fll.OUTPUT_NAMES], axis=1)


# ----------------------------------------------------------------------------- the text


def test_export_follows_the_design_mapping() -> None:
    rb = paper_initial()
    text = fll.to_fll(rb)
    lines = [ln.strip() for ln in text.splitlines()]
    assert "Engine: fuzzy_avoid" in lines
    for var in fll.INPUT_NAMES:
        k = lines.index(f"InputVariable: {var}")
        block = lines[k:k + 7]
        assert "term: VN Ramp 1.2 0.4" in block  # Ramp x3 x1
        assert "term: NR Triangle 0.4 1.2 2.0" in block  # Triangle x2 x4 x6
        assert "term: FR Ramp 1.2 2.0" in block  # Ramp x5 x7
        assert "lock-range: false" in block
    assert lines.count("defuzzifier: WeightedAverage") == 2
    assert lines.count("default: 0.0") == 2
    assert "conjunction: AlgebraicProduct" in lines
    assert "implication: none" in lines
    constants = [ln for ln in lines if re.fullmatch(r"term: r\d{3} Constant \S+", ln)]
    assert len(constants) == 2 * RULE_COUNT  # one output term per rule and output
    rules = [ln for ln in lines if ln.startswith("rule: ")]
    assert len(rules) == RULE_COUNT
    assert rules[25] == ("rule: if d1 is VN and d2 is VN and d3 is FR and d4 is FR and d5 is NR "
                         "then speed is r025 and steer is r025")
    # full precision: the steering centre of rule 1 appears as repr
    assert f"term: r001 Constant {float(rb.steer[1])!r}" in lines


def test_export_to_file_is_atomic_text(tmp_path: Path) -> None:
    rb = paper_initial()
    path = fll.export_fll(rb, tmp_path / "rb.fll")
    assert path.read_text() == fll.to_fll(rb)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rb.fll"]
    with pytest.raises(ValueError, match="identifier"):
        fll.to_fll(rb, name="two words")


# ----------------------------------------------------------------------------- (a) own reader


@pytest.mark.parametrize("seed", range(3))
def test_own_parser_reads_back_same_breakpoints_and_centres(seed: int) -> None:
    rb = random_rulebase(np.random.default_rng(seed))
    back = fll.parse_fll(fll.to_fll(rb))
    assert np.array_equal(back.breakpoints, rb.breakpoints)
    assert np.array_equal(back.speed, rb.speed)
    assert np.array_equal(back.steer, rb.steer)
    assert back.provenance == rb.provenance  # carried in the engine description


def test_degenerate_ramps_are_exported_one_nanometre_wide() -> None:
    rb = gap_rulebase(np.random.default_rng(3))
    back = fll.parse_fll(fll.to_fll(rb))
    x, xb = rb.breakpoints, back.breakpoints
    assert np.abs(xb - x).max() <= MIN_WIDTH * 1.0001
    assert xb[0, 0] == pytest.approx(0.9 - MIN_WIDTH, abs=1e-15)  # VN end moved, x3 kept
    assert xb[2, 0] == 0.9
    assert xb[1, 1] == pytest.approx(0.7 - MIN_WIDTH, abs=1e-15)  # NR left moved, top kept
    assert xb[5, 2] == pytest.approx(1.5 + MIN_WIDTH, abs=1e-15)  # NR right moved
    assert xb[6, 3] == pytest.approx(1.7 + MIN_WIDTH, abs=1e-15)  # FR end moved
    assert np.array_equal(back.centres, rb.centres)


def test_read_fll_from_file(tmp_path: Path) -> None:
    rb = random_rulebase(np.random.default_rng(9))
    back = fll.read_fll(fll.export_fll(rb, tmp_path / "x.fll"))
    assert np.array_equal(back.centres, rb.centres)
    with pytest.raises(fll.FllError, match=r"missing.fll: cannot read"):
        fll.read_fll(tmp_path / "missing.fll")


def _edit(text: str, old: str, new: str, count: int = 1) -> str:
    assert old in text
    return text.replace(old, new, count)


BAD_FLL = [
    ("no engine", lambda t: t.split("InputVariable: d1", 1)[1],
     r"'enabled' before any Engine"),
    ("unknown input", lambda t: _edit(t, "InputVariable: d5", "InputVariable: d6"),
     r"line \d+: unexpected input variable 'd6'"),
    ("missing input", lambda t: re.sub(r"InputVariable: d5.*?(?=OutputVariable)", "", t,
                                       flags=re.S),
     r"missing input variable\(s\) d5"),
    ("VN not a ramp", lambda t: _edit(t, "term: VN Ramp 1.2 0.4", "term: VN Triangle 0 0.4 1.2"),
     r"line \d+: d1.VN must be a Ramp"),
    ("VN increasing", lambda t: _edit(t, "term: VN Ramp 1.2 0.4", "term: VN Ramp 0.4 1.2"),
     r"d1.VN must be a decreasing Ramp"),
    ("bad number", lambda t: _edit(t, "term: FR Ramp 1.2 2.0", "term: FR Ramp 1.2 two"),
     r"not a number in '1.2 two'"),
    ("missing term", lambda t: _edit(t, "  term: FR Ramp 1.2 2.0\n", ""),
     r"line \d+: d1: missing term\(s\) FR"),
    ("wrong defuzzifier", lambda t: _edit(t, "defuzzifier: WeightedAverage", "defuzzifier: "
                                          "Centroid 100"),
     r"speed: defuzzifier must be WeightedAverage"),
    ("wrong conjunction", lambda t: _edit(t, "conjunction: AlgebraicProduct",
                                          "conjunction: Minimum"),
     r"conjunction must be AlgebraicProduct"),
    ("non-constant output", lambda t: _edit(t, "term: r007 Constant", "term: r007 Linear"),
     r"speed: terms must be 'NAME Constant VALUE'"),
    ("duplicate rule", lambda t: _edit(t, "d5 is NR then speed is r001",
                                       "d5 is VN then speed is r001"),
     r"a second rule for labels VN VN VN VN VN"),
    ("four inputs", lambda t: _edit(t, "if d1 is VN and d2 is VN and d3 is VN and d4 is VN and "
                                    "d5 is VN then", "if d1 is VN and d2 is VN and d3 is VN and "
                                    "d4 is VN then"),
     r"a rule must use all of d1..d5"),
    ("missing rule", lambda t: re.sub(r"  rule: [^\n]*r242[^\n]*\n", "", t),
     r"1 of 243 rules missing, e.g. FR FR FR FR FR"),
    ("unknown term", lambda t: _edit(t, "then speed is r003", "then speed is r999"),
     r"speed has no term 'r999'"),
]


@pytest.mark.parametrize(("edit", "pattern"), [c[1:] for c in BAD_FLL],
                         ids=[c[0] for c in BAD_FLL])
def test_own_parser_refuses_other_systems(edit: object, pattern: str) -> None:
    text = edit(fll.to_fll(paper_initial()))  # type: ignore[operator]
    with pytest.raises(fll.FllError, match=r"^my.fll: .*" + pattern):
        fll.parse_fll(text, "my.fll")


# ----------------------------------------------------------------------------- (b) fuzzylite


@pytest.mark.parametrize("seed", range(3))
def test_fuzzylite_computes_the_same_outputs(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    rb = random_rulebase(rng)
    d = rng.uniform(X_MIN - 0.2, X_MAX + 0.3, (300, 5))
    d[:20] = rng.uniform(-1.0, 5.0, (20, 5))  # far outside the range: no clamping
    ref = rb.infer(d)
    got = fuzzylite_outputs(fll.to_fll(rb), d)
    assert np.abs(got - ref).max() < 1e-12
    # a consumer that clamps inputs to the declared range computes the same
    assert np.abs(fuzzylite_outputs(fll.to_fll(rb), d, lock_range=True) - ref).max() < 1e-12


def test_fuzzylite_on_paper_initial_and_default_rulebases() -> None:
    from fuzzy_avoid.files.rulebase_json import load_rulebase

    rng = np.random.default_rng(7)
    d = rng.uniform(0.3, 2.3, (300, 5))
    for rb in (paper_initial(), load_rulebase("default")):
        assert np.abs(fuzzylite_outputs(fll.to_fll(rb), d) - rb.infer(d)).max() < 1e-12


def test_fuzzylite_where_no_rule_fires_and_near_degenerate_sets() -> None:
    rng = np.random.default_rng(11)
    rb = gap_rulebase(rng)
    d = rng.uniform(0.2, 2.4, (400, 5))
    d[:50, 4] = rng.uniform(0.61, 0.89, 50)  # inside the d5 gap: nothing fires -> (0, 0)
    ref = rb.infer(d)
    assert not np.any(ref[:50])
    # stay > 2 nm away from the degenerate breakpoints, where the 1 nm widening applies
    far = np.all(np.abs(d[:, :, None] - rb.breakpoints.T[None]) > 2e-9, axis=(1, 2))
    assert far.sum() > 350
    got = fuzzylite_outputs(fll.to_fll(rb), d)
    assert np.abs(got[far] - ref[far]).max() < 1e-12
    assert not np.any(got[:50])
