"""The shipped launch files (launch/*.launch.py), checked statically against the specs, and
run where launch_ros is importable.

launch and launch_ros are not on PyPI, so here the files are read as Python source: each
parses, defines generate_launch_description, names only this package's executables with
their spec's node name and their own config file, only parameters the spec has (given as
the spec's type, and with launch-argument defaults the node accepts), only remappings of
topics the spec lists, uses every launch argument it declares and declares every one it
uses, and includes only launch files that exist with arguments they declare.  On a real
ROS install the same test module also launches every file (see the last test).
"""

from __future__ import annotations

import ast
import importlib.util
import os
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import pytest
import yaml

from conftest import REPO, RosHarness
from fuzzy_avoid.core.interfaces import SONAR_TOPICS
from fuzzy_avoid.errors import ParameterError
from fuzzy_avoid.ros.params import NodeSpec, Param, coerce
from fuzzy_avoid.ros.specs import SPECS

LAUNCH = REPO / "launch"
LAUNCH_FILES = sorted(p.name for p in LAUNCH.glob("*.launch.py"))
#: Parameters every node has besides its spec's.
BUILT_IN = {"use_sim_time": Param("use_sim_time", False, "")}
#: What a launch file may import (public launch / launch_ros API).
ALLOWED_IMPORTS = {
    "launch": {"LaunchDescription"},
    "launch.actions": {"DeclareLaunchArgument", "IncludeLaunchDescription"},
    "launch.substitutions": {"LaunchConfiguration", "PathJoinSubstitution"},
    "launch.launch_description_sources": {"PythonLaunchDescriptionSource"},
    "launch_ros.actions": {"Node"},
    "launch_ros.parameter_descriptions": {"ParameterValue"},
    "launch_ros.substitutions": {"FindPackageShare"},
}
KINDS = {"str": str, "bool": bool, "int": int, "float": float}


def spec_names(spec: NodeSpec) -> set[str]:
    """The topic and service names of a spec's interfaces ("pub  odom  nav_msgs/...")."""
    names: set[str] = set()
    for line in spec.interfaces:
        tokens = line.split()[1:]
        for tok in tokens:
            if "/msg/" in tok or "/srv/" in tok:
                break
            if tok == ".." or tok.startswith("<"):
                continue
            names.add(tok)
        if "sonar/s01" in names and "sonar/s24" in names:
            names.update(SONAR_TOPICS)
    return names


@dataclass
class Parsed:
    """What one launch file declares, uses and starts."""

    name: str
    tree: ast.Module
    declared: dict[str, str | None] = field(default_factory=dict)  # argument -> default
    used: set[str] = field(default_factory=set)
    nodes: list[ast.Call] = field(default_factory=list)
    includes: list[ast.Call] = field(default_factory=list)


def _call_name(node: ast.AST) -> str | None:
    if isinstance(node, ast.Call):
        f = node.func
        return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
    return None


def _kw(call: ast.Call, name: str) -> ast.expr | None:
    return next((k.value for k in call.keywords if k.arg == name), None)


def _const(node: ast.AST | None) -> Any:
    return node.value if isinstance(node, ast.Constant) else None


@cache
def parsed(name: str) -> Parsed:
    tree = ast.parse((LAUNCH / name).read_text(encoding="utf-8"), filename=name)
    out = Parsed(name, tree)
    for node in ast.walk(tree):
        call = _call_name(node)
        assert isinstance(node, ast.AST)
        if call == "DeclareLaunchArgument":
            assert isinstance(node, ast.Call)
            arg = _const(node.args[0])
            assert isinstance(arg, str), f"{name}: a launch argument's name must be literal"
            default = _kw(node, "default_value")
            assert default is None or isinstance(_const(default), str), (name, arg)
            out.declared[arg] = _const(default)
            assert isinstance(_const(_kw(node, "description")), str), (name, arg)
        elif call == "LaunchConfiguration":
            assert isinstance(node, ast.Call)
            if isinstance(_const(node.args[0]), str):  # (the helper value() passes a name)
                out.used.add(_const(node.args[0]))
        elif call == "Node":
            assert isinstance(node, ast.Call)
            out.nodes.append(node)
        elif call == "IncludeLaunchDescription":
            assert isinstance(node, ast.Call)
            out.includes.append(node)
    # the helper `value(argument, kind)` wraps LaunchConfiguration(argument)
    for node in ast.walk(tree):
        if _call_name(node) == "value":
            assert isinstance(node, ast.Call)
            assert isinstance(_const(node.args[0]), str), f"{name}: value() of a literal"
            out.used.add(_const(node.args[0]))
    return out


def _as_parameter(text: str, kind: type | None) -> Any:
    """A launch argument's text as launch_ros turns it into a parameter value."""
    return text if kind is str else yaml.safe_load(text)


def _check_value(where: str, param: Param, text: str, kind: type | None) -> None:
    value = _as_parameter(text, kind)
    try:
        coerce(param, value)
    except ParameterError as exc:
        if param.name == "output" or param.name == "record":
            return  # required: the launch argument has no usable default on purpose
        raise AssertionError(f"{where}: {exc}") from None


def node_parameters(p: Parsed) -> list[tuple[NodeSpec, Param, str, type | None]]:
    """(spec, parameter, launch argument, kind) for every parameter a Node takes from an
    argument via ``value(argument, kind)``; checks the rest of each Node on the way."""
    found = []
    for call in p.nodes:
        where = f"{p.name}:{call.lineno}"
        assert _const(_kw(call, "package")) == "fuzzy_avoid", where
        executable = _const(_kw(call, "executable"))
        assert executable in SPECS, f"{where}: unknown executable {executable!r}"
        spec = SPECS[executable]
        # the config file's key is the node name: a renamed node would ignore its file
        assert _const(_kw(call, "name")) == spec.node_name, \
            f"{where}: the node name must be {spec.node_name!r}"
        params = _kw(call, "parameters")
        assert isinstance(params, ast.List), where
        configs = [_const(e.args[0]) for e in params.elts if _call_name(e) == "config"]
        assert configs == [executable], f"{where}: must load config/{executable}.yaml"
        assert (REPO / "config" / f"{executable}.yaml").is_file()
        known = {q.name: q for q in spec.params} | BUILT_IN
        for element in params.elts:
            if not isinstance(element, ast.Dict):
                continue
            for key, val in zip(element.keys, element.values, strict=True):
                name = _const(key)
                assert name in known, f"{where}: {executable} has no parameter {name!r}"
                assert _call_name(val) == "value", f"{where}: {name}: use value(arg, kind)"
                assert isinstance(val, ast.Call)
                arg = _const(val.args[0])
                kind_node = val.args[1] if len(val.args) > 1 else None
                kind = KINDS[kind_node.id] if isinstance(kind_node, ast.Name) else None
                default = known[name].default
                expected = None if isinstance(default, list) else type(default)
                assert kind is expected, f"{where}: {name} is {type(default).__name__}"
                found.append((spec, known[name], arg, kind))
        remaps = _kw(call, "remappings")
        if remaps is not None:
            assert isinstance(remaps, ast.List), where
            for pair in remaps.elts:
                assert isinstance(pair, ast.Tuple), where
                source = _const(pair.elts[0])
                assert source in spec_names(spec), f"{where}: {executable} has no {source!r}"
    return found


def test_there_are_launch_files_for_every_stage() -> None:
    assert set(LAUNCH_FILES) >= {
        "sim_avoidance.launch.py", "sim_teleop_record.launch.py", "sim_trainer.launch.py",
        "demo_record.launch.py", "demo_train.launch.py", "demo_navigate.launch.py"}


def test_interface_names_parse() -> None:
    assert "cmd_vel" in spec_names(SPECS["sim_node"])
    assert "sonar/s13" in spec_names(SPECS["avoidance"])
    assert "/tf_static" in spec_names(SPECS["sim_node"])
    assert all(spec_names(s) for s in SPECS.values())


@pytest.mark.parametrize("name", LAUNCH_FILES)
def test_a_launch_file_names_only_what_exists(name: str) -> None:
    p = parsed(name)
    functions = [n.name for n in p.tree.body if isinstance(n, ast.FunctionDef)]
    assert "generate_launch_description" in functions
    for node in ast.walk(p.tree):
        if isinstance(node, ast.ImportFrom):
            assert node.module in ALLOWED_IMPORTS, f"{name}: imports {node.module}"
            assert {a.name for a in node.names} <= ALLOWED_IMPORTS[node.module], name
        assert not isinstance(node, ast.Import), f"{name}: plain import"
    assert p.used == set(p.declared), f"{name}: declared {sorted(p.declared)}, used " \
        f"{sorted(p.used)}"
    assert p.nodes or p.includes
    for _spec, param, arg, kind in node_parameters(p):
        default = p.declared[arg]
        if default is not None:
            _check_value(f"{name}: argument {arg}", param, default, kind)
    for inc in p.includes:
        target = [_const(e) for e in ast.walk(inc) if isinstance(_const(e), str)
                  and str(_const(e)).endswith(".launch.py")]
        assert len(target) == 1 and target[0] in LAUNCH_FILES, f"{name}: includes {target}"
        included = parsed(target[0])
        args = _kw(inc, "launch_arguments")
        assert isinstance(args, ast.Call) and isinstance(args.func, ast.Attribute)
        passed = args.func.value
        assert isinstance(passed, ast.Dict)
        given = {_const(k): v for k, v in zip(passed.keys, passed.values, strict=True)}
        assert set(given) <= set(included.declared), f"{name}: {target[0]} does not " \
            f"declare {sorted(set(given) - set(included.declared))}"
        required = {a for a, d in included.declared.items() if d is None}
        assert required <= set(given), f"{name}: {target[0]} needs {sorted(required)}"
        # a literal value must suit every parameter it reaches
        for _spec, param, arg, kind in node_parameters(included):
            literal = _const(given.get(arg))
            if isinstance(literal, str):
                _check_value(f"{name} -> {target[0]}: {arg}", param, literal, kind)


def test_the_checker_catches_what_it_is_for(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                             ) -> None:
    good = (LAUNCH / "sim_avoidance.launch.py").read_text(encoding="utf-8")
    bad_cases = {  # what: (text, the complaint)
        "parameter": (good.replace('"rule_base": value', '"rulebase": value'),
                      "has no parameter 'rulebase'"),
        "type": (good.replace('value("lockstep", bool)', 'value("lockstep", str)'),
                 "lockstep is bool"),
        "default": (good.replace('"world", default_value="rooms"',
                                 '"world", default_value=""'), "argument world"),
        "argument": (good.replace('value("rule_base", str)', 'value("rule_bass", str)'),
                     "used"),
        "executable": (good.replace('executable="avoidance"', 'executable="avoid"'),
                       "unknown executable"),
        "name": (good.replace('name="avoidance"', 'name="avoider"'), "node name must be"),
        "remap": (good.replace('output="screen",\n            parameters=[config("avoidance")',
                               'output="screen", remappings=[("cmdvel", "x")],\n'
                               '            parameters=[config("avoidance")'),
                  "has no 'cmdvel'"),
    }
    monkeypatch.setattr(sys.modules[__name__], "LAUNCH", tmp_path)
    for what, (text, complaint) in bad_cases.items():
        assert text != good, what
        (tmp_path / f"{what}.launch.py").write_text(text, encoding="utf-8")
        parsed.cache_clear()
        with pytest.raises(AssertionError, match=complaint):
            test_a_launch_file_names_only_what_exists(f"{what}.launch.py")
    (tmp_path / "good.launch.py").write_text(good, encoding="utf-8")
    parsed.cache_clear()
    test_a_launch_file_names_only_what_exists("good.launch.py")
    parsed.cache_clear()


# ---------------------------------------------------------------- run them (a ROS install)

HAVE_LAUNCH_ROS = importlib.util.find_spec("launch_ros") is not None
#: What each top-level file is launched with in the test, and the nodes it must bring up.
RUNS = {
    "sim_avoidance.launch.py": ([], ["sim_node", "avoidance"]),
    "sim_teleop_record.launch.py": (["record:={tmp}/bag", "source:=demonstrator",
                                     "prefix:=", "lockstep:=true"], ["sim_node", "teleop"]),
    "sim_trainer.launch.py": (["output:={tmp}/rb.json", "rl_steps:=1000000"],
                              ["sim_node", "trainer"]),
    "demo_record.launch.py": (["bag:={tmp}/bag"], ["sim_node", "teleop"]),
    "demo_train.launch.py": (["bag:=" + str(REPO / "bags" / "rooms_demo_a"),
                              "output:={tmp}/rb.json", "rl_steps:=1000000"],
                             ["sim_node", "trainer"]),
    "demo_navigate.launch.py": (["rule_base:=default"], ["sim_node", "avoidance"]),
}
_RUNNER = """
import sys
import launch
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
args = [tuple(a.split(":=", 1)) for a in sys.argv[2:]]
service = launch.LaunchService(argv=sys.argv[2:])
service.include_launch_description(IncludeLaunchDescription(
    PythonLaunchDescriptionSource(sys.argv[1]), launch_arguments=args))
sys.exit(service.run())
"""


def _prefix(tmp: Path) -> Path:
    """An install prefix holding this source tree's launch and config files (not the
    possibly older copies an editable install made) and the executables, which run the
    python3 on PATH (the test's, see below)."""
    prefix = tmp / "prefix"
    (prefix / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (prefix / "share" / "ament_index" / "resource_index" / "packages" / "fuzzy_avoid").touch()
    share = prefix / "share" / "fuzzy_avoid"
    shutil.copytree(REPO / "launch", share / "launch")
    shutil.copytree(REPO / "config", share / "config")
    shutil.copy(REPO / "package.xml", share)
    shutil.copytree(REPO / "scripts", prefix / "lib" / "fuzzy_avoid")
    return prefix


def test_the_run_is_planned_for_every_file() -> None:
    assert sorted(RUNS) == LAUNCH_FILES


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.skipif(not HAVE_LAUNCH_ROS, reason="launch_ros is not importable (it is not on "
                    "PyPI; every ROS 2 install has it): the static checks above stand in")
@pytest.mark.parametrize("name", LAUNCH_FILES)
def test_a_launch_file_brings_its_nodes_up(name: str, ros: RosHarness,
                                           tmp_path: Path) -> None:  # pragma: no cover
    args, nodes = RUNS[name]
    prefix = _prefix(tmp_path)
    env = dict(os.environ, AMENT_PREFIX_PATH=f"{prefix}{os.pathsep}"
               f"{os.environ.get('AMENT_PREFIX_PATH', '')}", ROS_HOME=str(tmp_path / "ros"),
               PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    log = (tmp_path / "launch.log").open("wb")
    proc = subprocess.Popen(
        [sys.executable, "-c", _RUNNER, str(prefix / "share" / "fuzzy_avoid" / "launch" / name),
         *(a.format(tmp=tmp_path) for a in args)],
        stdout=log, stderr=subprocess.STDOUT, env=env, cwd=tmp_path, start_new_session=True)
    try:
        probe = ros.node("launch_probe")
        ros.spin_until(lambda: set(nodes) <= set(probe.get_node_names()) or
                       proc.poll() is not None, timeout=90, what=f"{nodes} from {name}")
        assert proc.poll() is None, (tmp_path / "launch.log").read_text()
        assert set(nodes) <= set(probe.get_node_names())
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
        log.close()
    text = (tmp_path / "launch.log").read_text(errors="replace")
    assert "Traceback" not in text and "unknown parameter" not in text, text
