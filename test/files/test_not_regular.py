"""Paths that would block a read (FIFOs) are refused before they are opened."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from conftest import exe
from fuzzy_avoid.bag.inspect import scan_bag
from fuzzy_avoid.bag.reader import bag_info
from fuzzy_avoid.errors import BagError, RuleBaseFileError, WorldError
from fuzzy_avoid.files.atomic import not_regular
from fuzzy_avoid.files.rulebase_json import load_rulebase
from sim_node.world import load_world


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    path = tmp_path / "x.mcap"
    os.mkfifo(path)
    return path


def test_not_regular_names_what_the_path_is(tmp_path: Path, fifo: Path) -> None:
    assert not_regular(fifo) == "is a FIFO (named pipe), not a regular file"
    assert not_regular(tmp_path) == "is a directory, not a regular file"
    assert not_regular(tmp_path / "missing") is None
    (tmp_path / "f").write_text("x")
    assert not_regular(tmp_path / "f") is None


def test_rule_bases_bags_and_worlds_refuse_a_fifo(fifo: Path) -> None:
    with pytest.raises(RuleBaseFileError, match="is a FIFO"):
        load_rulebase(fifo)
    with pytest.raises(BagError, match="is a FIFO"):
        bag_info(fifo)
    with pytest.raises(BagError, match="is a FIFO"):
        scan_bag(fifo)
    with pytest.raises(WorldError, match="is a FIFO"):
        load_world(fifo)


@pytest.mark.parametrize("args", [["rulebase", "show"], ["bag", "info"]])
def test_the_cli_answers_at_once_on_a_fifo(fifo: Path, args: list[str]) -> None:
    res = subprocess.run([*exe("fuzzy-avoid"), *args, str(fifo)], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 1 and "is a FIFO" in res.stderr and str(fifo) in res.stderr
