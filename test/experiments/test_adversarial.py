"""Issue 20.4 in the batch simulator: behind the guard, no rule base touches an obstacle --
full speed ahead, full turns, random centres, a rule base trained on 300 pairs -- from
random free starts in generated worlds.  Without the guard the same runs collide (the
rule bases are adversarial, the property is not vacuous).  bench/bench_any_rulebase.py
runs the same property over many more runs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO
from fuzzy_avoid.core.safety import GUARD_OFF
from fuzzy_avoid.experiments.adversarial import adversarial_rule_bases, guarded_contacts
from fuzzy_avoid.experiments.generalize import world_seeds
from fuzzy_avoid.files.rulebase_json import load_rulebase

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def weak(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("weak") / "weak_sl.json"
    subprocess.run([sys.executable, "-m", "fuzzy_avoid", "train-sl", "-o", str(out),
                    "--max-samples", "300", "--quiet", str(REPO / "bags" / "rooms_demo_a")],
                   check=True, capture_output=True)
    return out


def test_no_rule_base_makes_contact_behind_the_guard(weak: Path) -> None:
    rbs = {**adversarial_rule_bases(random_count=3), "trained_300": load_rulebase(str(weak))}
    seeds = world_seeds("tune", 4)
    got = guarded_contacts(rbs, seeds, starts=24, steps=300)
    assert {name: row["collided"] for name, row in got.items()} == dict.fromkeys(rbs, 0), got
    for name, row in got.items():
        assert row["runs"] == 24 * len(seeds)
        # the guard holds by letting the robots move, not by freezing them
        assert row["distance_m"] > 1.0, (name, row)
    # the same runs unguarded: the adversaries do collide
    bare = guarded_contacts({k: rbs[k] for k in ("straight", "turn_left")}, seeds,
                            starts=24, steps=300, guard=GUARD_OFF)
    assert all(row["collided"] > 0 for row in bare.values()), bare
