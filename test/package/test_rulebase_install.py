"""The shipped default rule base is found when the package is installed from a wheel.

An installed package is its unpacked wheel in site-packages: this test builds the wheel from
a clean copy of the source, unpacks it, and loads ``default`` from there with the working
directory at / -- so the file must be in the wheel (package data) and found through
importlib.resources, not through the source tree.  (test_install.py covers the pip, editable
and colcon layouts for the executables.)
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import REPO

pytestmark = pytest.mark.slow

_IGNORE = shutil.ignore_patterns(".venv", ".git", "build", "install", "log", "*.egg-info",
                                 "__pycache__", ".*_cache", "out", "demo_out")


def test_default_rulebase_ships_in_the_wheel(tmp_path: Path) -> None:
    src = tmp_path / "src"
    shutil.copytree(REPO, src, ignore=_IGNORE, symlinks=True)
    wheels = tmp_path / "wheels"
    res = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
         "-w", str(wheels), str(src)],
        capture_output=True, text=True, timeout=600,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    (wheel,) = wheels.glob("fuzzy_avoid-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        assert "fuzzy_avoid/data/default_rulebase.json" in zf.namelist()
        site = tmp_path / "site"
        zf.extractall(site)
    shutil.rmtree(src)  # an install does not depend on the source tree
    probe = (
        "import fuzzy_avoid, fuzzy_avoid.files.rulebase_json as io; print(fuzzy_avoid.__file__); "
        "rb = io.load_rulebase('default'); print(len(rb.steer)); "
        "print(io.default_rulebase_resource())"
    )
    env = dict(os.environ, PYTHONPATH=str(site))
    res = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=120, cwd="/", env=env)
    assert res.returncode == 0, res.stderr
    module_file, count, resource = res.stdout.split()
    assert Path(module_file).is_relative_to(site)  # the installed copy, not the source tree
    assert count == "243"
    assert Path(resource).is_relative_to(site)
