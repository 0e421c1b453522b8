"""The rules the package layout keeps (docs/design.md, "Layers"), checked on the source.

Layers, lowest first; a module imports only from its own layer or from lower ones (and no
import cycle closes within a layer), so the folders are a picture of the dependencies:

0. ``fuzzy_avoid`` itself, ``fuzzy_avoid.errors``, ``fuzzy_avoid.progress``
1. ``fuzzy_avoid.core`` -- the method, numpy only
2. ``fuzzy_avoid.files`` -- file formats
3. ``fuzzy_avoid.bag`` -- rosbag2 / MCAP
4. ``sim_node`` and ``teleop`` libraries (everything but their ``ros`` sub-packages)
5. ``fuzzy_avoid.training``, ``fuzzy_avoid.plots``
6. ``fuzzy_avoid.experiments``
7. the ROS layer, adapters and node shells only: ``fuzzy_avoid.ros``, ``sim_node.ros``,
   ``teleop.ros`` (and the ``__main__`` of ``sim_node`` and ``teleop``)
8. ``fuzzy_avoid.demo`` -- the end-to-end demo, an application on top of the nodes
9. ``fuzzy_avoid.cli``

The ROS layer adapts what lies below it and nothing else: no plots, no experiments, no
application, no other package's node shell, and it starts no processes.
"""

from __future__ import annotations

import ast
import inspect
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

from conftest import REPO

PACKAGES = ("fuzzy_avoid", "sim_node", "teleop")
#: (module prefix, layer); the longest matching prefix decides.
LAYERS = (
    ("fuzzy_avoid", 0), ("fuzzy_avoid.errors", 0), ("fuzzy_avoid.progress", 0),
    ("fuzzy_avoid.core", 1),
    ("fuzzy_avoid.files", 2),
    ("fuzzy_avoid.bag", 3),
    ("sim_node", 4), ("teleop", 4),
    ("fuzzy_avoid.training", 5), ("fuzzy_avoid.plots", 5),
    ("fuzzy_avoid.experiments", 6),
    ("fuzzy_avoid.ros", 7), ("sim_node.ros", 7), ("sim_node.__main__", 7),
    ("teleop.ros", 7), ("teleop.__main__", 7),
    ("fuzzy_avoid.demo", 8),
    ("fuzzy_avoid.cli", 9), ("fuzzy_avoid.__main__", 9),
)
#: The layers whose modules must load neither rclpy nor matplotlib.
ROS_FREE = ("fuzzy_avoid.errors", "fuzzy_avoid.progress", "fuzzy_avoid.core",
            "fuzzy_avoid.files", "fuzzy_avoid.bag", "sim_node", "teleop")
#: The ROS layer (adapters and node shells).
ROS_LAYER = 7
#: Below the ROS layer but not for it to import: what the applications draw and measure with.
NOT_ADAPTED = ("fuzzy_avoid.plots", "fuzzy_avoid.experiments")
#: The one module above the ROS layer that may import rclpy: the demo's observer node.
RCLPY_APPLICATIONS = ("fuzzy_avoid.demo.observer",)
MAX_LINES = 600


def module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


@cache
def modules() -> dict[str, Path]:
    """Every source module of the three packages, by dotted name."""
    return {module_name(p): p for pkg in PACKAGES for p in sorted((REPO / pkg).rglob("*.py"))}


def layer(module: str) -> tuple[int, str]:
    """(layer, the prefix that put it there)."""
    best = max((p for p, _ in LAYERS if module == p or module.startswith(p + ".")), key=len)
    return dict(LAYERS)[best], best


@cache
def imports(module: str) -> frozenset[str]:
    """The package modules ``module`` imports, anywhere in it (TYPE_CHECKING blocks aside)."""
    tree = ast.parse(modules()[module].read_text(encoding="utf-8"))
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) \
                and node.test.id == "TYPE_CHECKING":
            skip.update(id(sub) for sub in ast.walk(node))
    found: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{module}: relative import (use absolute imports)"
            names = [f"{node.module}.{a.name}" for a in node.names] + [str(node.module)]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        for name in names:
            parts = name.split(".")
            for k in range(len(parts), 0, -1):
                candidate = ".".join(parts[:k])
                if candidate in modules():
                    if candidate != module:
                        found.add(candidate)
                    break
    return frozenset(found)


def third_party_imports(module: str) -> set[str]:
    tree = ast.parse(modules()[module].read_text(encoding="utf-8"))
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module.split(".")[0])
        elif isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
    return out


def test_the_method_layers_load_neither_rclpy_nor_matplotlib() -> None:
    names = [m for m in modules() if any(m == p or m.startswith(p + ".") for p in ROS_FREE)
             and layer(m)[0] < 7]
    probe = (
        "import importlib, sys\n"
        f"for name in {names!r}:\n"
        "    importlib.import_module(name)\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'matplotlib'))\n"
        "print(' '.join(bad))\n"
    )
    res = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=120, cwd=REPO)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "", f"loaded by the ROS-free layers: {res.stdout.strip()}"
    assert len(names) > 30  # the probe saw the layers it is meant to see


def test_only_the_bag_package_imports_the_bag_libraries() -> None:
    users = sorted(m for m in modules() if third_party_imports(m) & {"mcap", "rosbags"}
                   and not m.startswith("fuzzy_avoid.bag"))
    assert users == []


def test_only_the_ros_layer_imports_rclpy() -> None:
    users = sorted(m for m in modules() if "rclpy" in third_party_imports(m)
                   and layer(m)[0] != ROS_LAYER and m not in RCLPY_APPLICATIONS)
    assert users == []


def ros_layer_may_import(module: str, dep: str) -> bool:
    """May ``module`` of the ROS layer import ``dep``?

    What it adapts (any layer below but the plots and the experiments), the shared adapters
    of ``fuzzy_avoid.ros``, and its own package's shell; never an application, nor another
    package's shell (``fuzzy_avoid.ros`` does not reach into ``teleop.ros``).
    """
    theirs, prefix = layer(dep)
    if theirs < ROS_LAYER:
        return not any(dep == p or dep.startswith(p + ".") for p in NOT_ADAPTED)
    if theirs > ROS_LAYER:
        return False
    return prefix == "fuzzy_avoid.ros" or dep.split(".")[0] == module.split(".")[0]


@pytest.mark.parametrize(("module", "dep"), [
    ("fuzzy_avoid.ros.specs", "fuzzy_avoid.experiments.table6"),
    ("fuzzy_avoid.ros.avoidance_node", "fuzzy_avoid.plots.navigation"),
    ("fuzzy_avoid.ros.trainer_node", "fuzzy_avoid.demo.launcher"),
    ("fuzzy_avoid.ros.trainer_node", "fuzzy_avoid.cli.app"),
    ("fuzzy_avoid.ros.readings", "teleop.ros.node"),
    ("sim_node.ros.node", "teleop.ros.tap"),
    ("teleop.ros.node", "sim_node.ros.markers"),
])
def test_the_ros_layer_rule_refuses_what_it_must(module: str, dep: str) -> None:
    assert not ros_layer_may_import(module, dep)


def test_the_ros_layer_holds_adapters_and_node_shells_only() -> None:
    shells = [m for m in modules() if layer(m)[0] == ROS_LAYER]
    wrong = sorted(f"{m} imports {dep}" for m in shells for dep in imports(m)
                   if not ros_layer_may_import(m, dep))
    launching = sorted(m for m in shells if "subprocess" in third_party_imports(m))
    assert wrong == []
    assert launching == [], "starting processes is the applications' (fuzzy_avoid.demo)"
    # what the layer does adapt: the method, bags, training, the simulator and teleop libraries
    adapted = {layer(dep)[1] for m in shells for dep in imports(m)}
    assert {"fuzzy_avoid.core", "fuzzy_avoid.bag", "fuzzy_avoid.training", "sim_node",
            "teleop"} <= adapted


def test_imports_go_down_the_layers() -> None:
    wrong = []
    for m in modules():
        mine, _ = layer(m)
        for dep in imports(m):
            theirs, _ = layer(dep)
            if theirs > mine:
                wrong.append(f"{m} (layer {mine}) imports {dep} (layer {theirs})")
    assert wrong == []


def test_no_import_cycles() -> None:
    graph = {m: imports(m) for m in modules()}
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for dep in sorted(graph[node]):
            if state.get(dep) == 1:
                cycles.append([*path[path.index(dep):], dep])
            elif dep not in state:
                visit(dep, [*path, dep])
        state[node] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert cycles == []


def test_every_exception_the_package_defines_derives_from_fuzzy_avoid_error() -> None:
    import importlib

    from fuzzy_avoid.errors import FuzzyAvoidError

    found = []
    for name in modules():
        if name.endswith("__main__"):
            continue
        module = importlib.import_module(name)
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if cls.__module__ == name and issubclass(cls, BaseException):
                found.append(cls)
    assert len(found) >= 10
    assert [c.__qualname__ for c in found if not issubclass(c, FuzzyAvoidError)] == []


@pytest.mark.parametrize("module", sorted(m for m in modules() if not m.endswith("__init__")))
def test_no_source_module_is_over_600_lines(module: str) -> None:
    lines = modules()[module].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_LINES, f"{module}: {lines} lines"


def test_the_repository_refers_to_no_file_outside_it() -> None:
    tracked = subprocess.run(["git", "ls-files"], capture_output=True, text=True, cwd=REPO,
                             check=True).stdout.split()
    needles = ("DESIGN" + ".md", "../" + "shared")  # spelled so that this file is no offender
    offenders = []
    for rel in tracked:
        path = REPO / rel
        if rel == "docs/design.md" or path.suffix in (".mcap", ".png") or not path.is_file():
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        if any(n in text for n in needles):
            offenders.append(rel)
    assert offenders == []
