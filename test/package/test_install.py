"""The three ways to install the package each give the `ros2 run` contract.

`ros2 run fuzzy_avoid EXE` finds the prefix of `fuzzy_avoid` in the ament index (a marker
file under a prefix of AMENT_PREFIX_PATH) and runs PREFIX/lib/fuzzy_avoid/EXE.  Each test
installs into a fresh prefix, asks `ament_index_python` for the prefix and runs every
executable's `--help` through that path.

The fresh venvs see the dev venv's site-packages through a .pth file instead of downloading
ROS 2 again; what is installed into them (and checked) is this package alone.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from conftest import REPO

EXECUTABLES = ["sim_node", "teleop", "trainer", "avoidance"]
#: What an install of this package puts into site-packages (packages, dist-info).
OWN_DISTRIBUTION = {"fuzzy_avoid", "sim_node", "teleop"}
pytestmark = pytest.mark.slow


def _copy_source(dest: Path) -> Path:
    """A clean copy of the source tree (no venv, no build outputs), like a fresh clone."""
    ignore = shutil.ignore_patterns(
        ".venv", ".git", "build", "install", "log", "*.egg-info", "__pycache__", ".*_cache",
        "out", "demo_out",
    )
    shutil.copytree(REPO, dest, ignore=ignore, symlinks=True)
    return dest


def _fresh_venv(path: Path) -> Path:
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(path)], check=True)
    # Borrow the dev venv's packages (ROS 2, numpy, setuptools) without installing them again
    # -- all but this package's own: where the running venv holds a (non-editable) install of
    # it, the fresh venv would import that copy instead of the one installed into it.
    site = Path(sysconfig.get_paths(vars={"base": str(path), "platbase": str(path)})["purelib"])
    site.mkdir(parents=True, exist_ok=True)
    borrowed = path / "borrowed-site-packages"
    borrowed.mkdir()
    for entry in Path(sysconfig.get_paths()["purelib"]).iterdir():
        if entry.name.split("-")[0] not in OWN_DISTRIBUTION:
            (borrowed / entry.name).symlink_to(entry)
    (site / "_dev_site.pth").write_text(f"{borrowed}\n")
    return path


def _check_prefix(prefix_path: Path, env_extra: dict[str, str] | None = None) -> None:
    env = dict(os.environ, AMENT_PREFIX_PATH=str(prefix_path))
    env.update(env_extra or {})
    probe = (
        "from ament_index_python.packages import get_package_prefix, get_package_share_directory;"
        "print(get_package_prefix('fuzzy_avoid'));"
        "print(get_package_share_directory('fuzzy_avoid'))"
    )
    res = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 0, res.stderr
    prefix, share = res.stdout.split()
    assert Path(prefix).resolve() == prefix_path.resolve()
    assert (Path(share) / "package.xml").is_file()
    # `ros2 launch fuzzy_avoid X.launch.py` and the launch files' config lookups
    for folder, pattern in (("launch", "*.launch.py"), ("config", "*.yaml")):
        shipped = sorted(p.name for p in (REPO / folder).glob(pattern))
        assert shipped, folder
        assert sorted(p.name for p in (Path(share) / folder).glob(pattern)) == shipped
    for name in EXECUTABLES:
        path = Path(prefix) / "lib" / "fuzzy_avoid" / name
        assert path.is_file(), f"{path} missing"
        assert os.access(path, os.X_OK), f"{path} is not executable"
        # Run it the way `ros2 run` does: the file itself, not through a shell.
        run = subprocess.run(
            [str(path), "--help"], env=env, capture_output=True, text=True, timeout=60,
            cwd="/",
        )
        assert run.returncode == 0, f"{path} --help failed: {run.stderr}"
        assert run.stdout.startswith(f"{name} -- ")


_DATA_PROBE = """
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.experiments.baselines import BASELINES, available
from fuzzy_avoid.experiments.shipped import shipped_bags
from sim_node.world import world_names
import fuzzy_avoid, sim_node
controllers, missing = available()
print(len(load_rulebase('default').steer), len(controllers), len(BASELINES), sorted(missing),
      len(world_names()), len(shipped_bags()))
print(fuzzy_avoid.__file__)
print(sim_node.__file__)
"""


def _check_default_rulebase(python: Path, installed: Path,
                            env_extra: dict[str, str] | None = None) -> None:
    """The package data comes with the installed copy (imported from under ``installed``):
    the default rule base, every baseline controller of Tables VI/VII, the 14 shipped
    worlds and the two shipped bags."""
    res = subprocess.run(
        [str(python), "-c", _DATA_PROBE], capture_output=True, text=True, timeout=60, cwd="/",
        env=dict(os.environ, **(env_extra or {})),
    )
    lines = res.stdout.splitlines()
    assert len(lines) == 3, res.stdout + res.stderr
    assert lines[0].split() == ["243", "5", "5", "[]", "14", "2"], res.stdout + res.stderr
    for module in lines[1:]:
        assert Path(module).resolve().is_relative_to(installed.resolve()), (module, installed)


def test_pip_install_into_fresh_venv(tmp_path: Path) -> None:
    src = _copy_source(tmp_path / "src")
    venv = _fresh_venv(tmp_path / "venv")
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install",
         "--quiet", "--no-deps", str(src)],
        check=True, timeout=600,
    )
    shutil.rmtree(src)  # a real install does not depend on the source tree
    _check_prefix(venv)
    _check_default_rulebase(venv / "bin" / "python", venv)
    assert (venv / "bin" / "fuzzy-avoid").is_file()


def test_pip_editable_install(tmp_path: Path) -> None:
    src = _copy_source(tmp_path / "src")
    venv = _fresh_venv(tmp_path / "venv")
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install",
         "--quiet", "--no-deps", "-e", str(src)],
        check=True, timeout=600,
    )
    _check_prefix(venv)
    _check_default_rulebase(venv / "bin" / "python", src)
    # Editable: a change in the source is seen without reinstalling.
    marker = src / "fuzzy_avoid" / "_editable_probe.py"
    marker.write_text("VALUE = 42\n")
    res = subprocess.run(
        [str(venv / "bin" / "python"), "-c",
         "import fuzzy_avoid._editable_probe as m; print(m.VALUE)"],
        capture_output=True, text=True, timeout=60, cwd="/",
    )
    assert res.stdout.strip() == "42", res.stderr


def test_colcon_build(tmp_path: Path) -> None:
    colcon = Path(sys.executable).parent / "colcon"
    if not colcon.exists():
        pytest.fail("colcon is missing from the dev venv (a dev extra: pip install -e '.[dev]')")
    ws = tmp_path / "ws"
    _copy_source(ws / "src" / "fuzzy_avoid")
    res = subprocess.run(
        [str(colcon), "build", "--base-paths", "src", "--event-handlers", "console_direct-"],
        cwd=ws, capture_output=True, text=True, timeout=600,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    prefix = ws / "install" / "fuzzy_avoid"
    # On a ROS install, install/setup.sh puts the package's site-packages on PYTHONPATH.
    site = next(prefix.glob("lib/python3*/site-packages"))
    # and its `python3` is the one with rclpy: here, the dev venv's.
    env = {
        "PYTHONPATH": f"{site}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
        "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
    }
    _check_prefix(prefix, env)
    _check_default_rulebase(Path(sys.executable), prefix, env)
    # The user CLI sits next to the nodes: `ros2 run fuzzy_avoid fuzzy-avoid --help`.
    cli = prefix / "lib" / "fuzzy_avoid" / "fuzzy-avoid"
    run = subprocess.run([str(cli), "--version"], env=dict(os.environ, **env),
                         capture_output=True, text=True, timeout=60, cwd="/")
    assert run.returncode == 0 and run.stdout.startswith("fuzzy-avoid "), run.stderr
