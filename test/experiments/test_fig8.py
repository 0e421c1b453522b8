"""`fuzzy-avoid experiment fig8`: the single-pair runs, their files and the checks."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from fuzzy_avoid.cli.app import main
from fuzzy_avoid.core.constants import J_CONVERGED
from fuzzy_avoid.experiments.fig8 import GRID, run_pair


def test_fig8_writes_json_markdown_png(tmp_path: Path) -> None:
    assert main(["experiment", "fig8", "-o", str(tmp_path), "--repeats", "1"]) == 0
    data = json.loads((tmp_path / "fig8.json").read_text())
    ref = data["reference"]
    n = {a: ref[a]["iterations"] for a in ("gdrfpa", "gdr", "dr")}
    # What must hold (and what the experiment reports as its checks).
    assert n["gdrfpa"] < n["gdr"] < n["dr"]
    assert data["checks"] == {"gdrfpa_at_most_15": True,
                              "gdrfpa_fewer_than_gdr_fewer_than_dr": True,
                              "gdrfpa_varies_less_than_gdr": True,
                              "gdrfpa_varies_least": True, "all_converged": True}
    assert n["gdrfpa"] <= 15  # paper 13
    # Fig. 5's scales: the data (first error changes) and the chosen e beside the rejected
    scales = data["fig5_scales"]
    chosen = [r for r in scales["e"] if r["chosen"]]
    assert len(chosen) == 1 and chosen[0]["e"] == data["descent"]["controller"]["e"]
    assert chosen[0]["iterations"] == n["gdrfpa"]
    printed = next(r for r in scales["e"] if r["paper"])
    assert printed["e"] == 0.005 and printed["iterations"] > n["gdrfpa"]
    assert scales["e_rule"] == pytest.approx(2 * abs(data["first_changes"][0]))
    md_text = (tmp_path / "fig8.md").read_text()
    assert "## What limits DR and GDR" in md_text and "paper's printed e" in md_text
    for a in ("gdrfpa", "gdr", "dr"):
        j = ref[a]["j"]
        assert len(j) == n[a] + 1 and j[-1] <= J_CONVERGED < min(j[:-1])
        assert ref[a]["ms"] > 0
        assert len(data["grid"][a]) == len(GRID) ** 2
    assert n == {a: run_pair(a, 0.2, 0.2)["iterations"] for a in n}  # reproducible
    assert data["paper"]["gdrfpa"]["iterations"] == 13
    assert len(ref["gdrfpa"]["eta_trace"]) == n["gdrfpa"]
    md = (tmp_path / "fig8.md").read_text()
    assert "| GDRFPA | " + str(n["gdrfpa"]) + " | 13 |" in md
    assert "75.11" in md and "Produced by" in md
    assert (tmp_path / "fig8.png").read_bytes()[:4] == b"\x89PNG"
    assert data["provenance"]["parameters"] == {"repeats": 1}
    assert data["descent"]["centre_gain"] == pytest.approx((2.2 - 0.3) ** 2 / (math.pi / 3) ** 2)
    var = data["variant"]
    assert var["centre_gain"] == 1.0
    assert var["reference"]["gdrfpa"]["iterations"] == run_pair(
        "gdrfpa", 0.2, 0.2, centre_gain=1.0)["iterations"]
    assert "Variant: κ = 1" in md
