"""The README's result figures are what scripts/readme_figures.py makes from docs/results/.

Issue 24.1: a README figure that a fresh run does not give is not a result.  The README
holds generated blocks; these tests fail when a block and the committed JSON disagree, when
a block is missing, and when a cheap result no longer comes out of a re-run of its own
command (the seed and budget recorded in the JSON).
"""

from __future__ import annotations

import copy
import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType

import pytest

from conftest import REPO


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("readme_figures",
                                                  REPO / "scripts" / "readme_figures.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["readme_figures"] = module
    spec.loader.exec_module(module)
    return module


figures = _load()


def test_the_readme_is_what_the_committed_json_gives() -> None:
    readme = (REPO / "README.md").read_text()
    assert readme == figures.render(readme, figures.load_results()), (
        "README.md's figures are not what docs/results/ gives: run `make figures` "
        "(or `python scripts/readme_figures.py --check` for the diff)")


def test_a_changed_figure_in_the_json_changes_the_readme() -> None:
    """The check can fail: one number moved in one JSON gives another README."""
    readme = (REPO / "README.md").read_text()
    results = figures.load_results()
    moved = copy.deepcopy(results)
    moved["table3"]["final_ese"] = results["table3"]["final_ese"] + 0.01
    assert figures.render(readme, moved) != readme


def test_every_block_is_in_the_readme_and_has_its_json() -> None:
    readme = (REPO / "README.md").read_text()
    names = [m.group("name") for m in figures.MARK.finditer(readme)]
    assert sorted(names) == sorted(figures.BLOCKS)
    results = figures.load_results()
    for name, (files, _) in figures.BLOCKS.items():
        assert any(f in results for f in files), f"block {name}: no JSON in docs/results/"
    broken = readme.replace("<!-- figures:table6 -->", "<!-- figures:table6x -->")
    with pytest.raises(SystemExit, match="table6x"):
        figures.render(broken, results)


def test_the_committed_json_says_how_it_was_made() -> None:
    for path in sorted((REPO / "docs" / "results").glob("*.json")):
        prov = json.loads(path.read_text())["provenance"]
        assert prov["command"].startswith("fuzzy-avoid experiment "), path.name
        assert set(prov["cost"]) == {"wall_s", "cpu_s", "load"}, path.name
        assert prov["git_commit"], path.name


def test_differences_leave_out_only_what_no_rerun_reproduces() -> None:
    old = {"a": [1, {"ms": 3.0, "j": 0.5}], "provenance": {"date": "x", "parameters": {}}}
    same = {"a": [1, {"ms": 9.0, "j": 0.5}], "provenance": {"date": "y", "parameters": {}}}
    assert figures.differences(old, same) == []
    moved = copy.deepcopy(same)
    moved["a"][1]["j"] = 0.25
    assert figures.differences(old, moved) == [".a[1].j: committed 0.5, re-run 0.25"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["table3", "fig8"])
def test_a_rerun_of_a_cheap_result_reproduces_its_committed_json(name: str,
                                                                 tmp_path: Path) -> None:
    """The committed command, re-run from this tree, gives the committed JSON exactly
    (measured times and the provenance's date, commit and cost aside): the experiment is
    deterministic for its seed, and the README's numbers are the tree's.  Plain loops
    differ between numpy versions (the README says so), so the re-run needs the numpy the
    committed JSON names: the one a plain ``pip install .`` gives, as in CI."""
    import numpy

    made_with = json.loads((figures.RESULTS / f"{name}.json").read_text())["provenance"].get(
        "numpy")
    if made_with != numpy.__version__:
        pytest.skip(f"docs/results/{name}.json was made with numpy {made_with}, this is "
                    f"numpy {numpy.__version__}")
    found = figures.reproduce([name])
    assert found == {name: []}, "\n".join(found[name][:20])
