"""The shipped launch files (launch/*.launch.py), checked statically against the specs.

launch and launch_ros are not on PyPI, so here the files are read as Python source
(support/launch_files.py): each parses, defines generate_launch_description, imports only
the launch API it needs, names only this package's executables with their spec's node name
and their own config file, only parameters the spec has (given as the spec's type, with
launch-argument defaults the node accepts), only remappings of topics the spec lists, uses
every launch argument it declares and declares every one it uses.  Beyond that, what
`ros2 launch` showed going wrong: every process started ends the launch when it exits; the
programs a launch runs (teleop's terminal, `ros2 topic`) are declared in package.xml; an
include passes no arguments of its own (a value given there would silently replace the
user's, though `--show-args` lists it); `use_sim_time` follows `lockstep`.  The recipes of
the docs are checked in test_launch_recipes.py; test/launch_runs/ runs the files through
the real `ros2 launch` where a ROS install has it.
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from support import launch_files as lf
from support.launch_files import (
    Default,
    Parsed,
    call_name,
    check_value,
    closure,
    const,
    default_text,
    kw,
    node_parameters,
    parsed,
    spec_names,
)

from conftest import REPO
from fuzzy_avoid.ros.specs import SPECS

LAUNCH_FILES = lf.launch_files()
#: What a launch file may import (public launch / launch_ros API, two standard modules).
ALLOWED_IMPORTS = {
    "launch": {"LaunchDescription"},
    "launch.actions": {"DeclareLaunchArgument", "IncludeLaunchDescription", "OpaqueFunction",
                       "SetLaunchConfiguration", "Shutdown", "ExecuteProcess", "TimerAction"},
    "launch.substitutions": {"LaunchConfiguration", "PathJoinSubstitution"},
    "launch.launch_description_sources": {"PythonLaunchDescriptionSource"},
    "launch_ros.actions": {"Node"},
    "launch_ros.parameter_descriptions": {"ParameterValue"},
    "launch_ros.substitutions": {"FindPackageShare"},
}
ALLOWED_PLAIN_IMPORTS = {"shlex", "shutil"}
EXEC_DEPENDS = {e.text for e in ET.parse(REPO / "package.xml").getroot().findall("exec_depend")}


def programs(p: Parsed) -> dict[str, str]:
    """What each program a launch file runs besides the nodes is, by rosdep key: teleop's
    terminal (the TERMINAL constant) and every ExecuteProcess command (`ros2 topic`: the
    package ros2topic)."""
    out = {}
    if "TERMINAL" in p.constants:
        out[p.constants["TERMINAL"].split()[0]] = "TERMINAL"
    for call in p.processes:
        cmd = kw(call, "cmd")
        assert isinstance(cmd, ast.List), f"{p.name}:{call.lineno}: cmd must be a list"
        words = [const(e) for e in cmd.elts[:2]]
        key = f"ros2{words[1]}" if words[0] == "ros2" else words[0]
        out[str(key)] = " ".join(str(w) for w in words)
    return out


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
        if isinstance(node, ast.Import):
            assert {a.name for a in node.names} <= ALLOWED_PLAIN_IMPORTS, f"{name}: imports"
    # (what an including file declares, the included one uses: see the include test)
    unused = set() if p.includes else set(p.declared) - p.used
    assert p.used <= set(p.declared) and not unused, f"{name}: declared " \
        f"{sorted(p.declared)}, used {sorted(p.used)}"
    assert p.nodes or p.includes
    arguments = closure(name)
    for _spec, param, arg, kind in node_parameters(p):
        text = default_text(arguments, arg)
        if text is not None:
            check_value(f"{name}: argument {arg}", param, text, kind)


@pytest.mark.parametrize("name", LAUNCH_FILES)
def test_an_include_passes_nothing_that_hides_an_argument(name: str) -> None:
    """launch_arguments of an include replace what the user gives for the same name
    (`lockstep:=false` was listed by --show-args and silently ignored): an including file
    declares its own defaults instead, each one an argument the included file has, and a
    value given on the command line wins.  It passes on only what it declares, under the
    same name (launch insists that an include be given the arguments the included file
    requires)."""
    p = parsed(name)
    for inc in p.includes:
        given = kw(inc, "launch_arguments")
        if given is None:
            continue
        assert isinstance(given, ast.Call) and isinstance(given.func, ast.Attribute) and \
            isinstance(given.func.value, ast.Dict), f"{name}: launch_arguments={{...}}.items()"
        for key, val in zip(given.func.value.keys, given.func.value.values, strict=True):
            arg = const(key)
            assert call_name(val) == "LaunchConfiguration" and isinstance(val, ast.Call) and \
                const(val.args[0]) == arg and arg in p.declared, \
                f"{name}: an include passes {arg} a value of its own (declare a default instead)"
    if p.includes:
        below: set[str] = set()
        for inc in p.included():
            assert inc in LAUNCH_FILES, f"{name}: includes {inc}"
            below |= set(closure(inc))
        assert set(p.declared) <= below, f"{name}: declares {sorted(set(p.declared) - below)}" \
            " that no included file has"
        # the including file's defaults must suit the nodes they reach
        arguments = closure(name)
        for inc in p.included():
            for _spec, param, arg, kind in node_parameters(parsed(inc)):
                text = default_text(arguments, arg)
                if text is not None:
                    check_value(f"{name} -> {inc}: {arg}", param, text, kind)


@pytest.mark.parametrize("name", LAUNCH_FILES)
def test_every_process_ends_the_launch_when_it_exits(name: str) -> None:
    """A node or program the launch has no purpose without ends it (on_exit): a dead
    sim_node left teleop waiting, a finished trainer left sim_node running."""
    p = parsed(name)
    for call in [*p.nodes, *p.processes]:
        assert kw(call, "on_exit") is not None, f"{name}:{call.lineno}: no on_exit"
    if p.nodes or p.processes:
        ends = [n for n in p.tree.body if isinstance(n, ast.FunctionDef)
                and n.name == "end_launch"]
        assert ends, f"{name}: no end_launch"
        calls = {call_name(c) for c in ast.walk(ends[0])}
        assert {"Shutdown", "RuntimeError"} <= calls, \
            f"{name}: end_launch must shut down, and fail the launch on a failure"


@pytest.mark.parametrize("name", LAUNCH_FILES)
def test_use_sim_time_follows_lockstep(name: str) -> None:
    """In lockstep the stamps are sim time: a node on the wall clock judges freshness and
    durations on the wrong clock, so use_sim_time defaults to lockstep's value (and the
    launch refuses lockstep:=true use_sim_time:=false: test/launch_runs/)."""
    declared = parsed(name).declared
    if "use_sim_time" in declared:
        assert "lockstep" in declared, f"{name}: use_sim_time without lockstep"
        assert declared["use_sim_time"] == Default(argument="lockstep"), \
            f"{name}: the default of use_sim_time must be LaunchConfiguration('lockstep')"
    arguments = closure(name)
    if "use_sim_time" in arguments:
        assert default_text(arguments, "use_sim_time") == default_text(arguments, "lockstep")


def test_the_programs_the_launch_files_run_are_declared() -> None:
    """xterm (teleop's terminal for the keyboard) was run by default but declared nowhere:
    without it the launch died with a traceback.  Every program is an exec_depend."""
    found: dict[str, str] = {}
    for name in LAUNCH_FILES:
        found |= programs(parsed(name))
    assert set(found) <= EXEC_DEPENDS, f"not an exec_depend: {sorted(set(found) - EXEC_DEPENDS)}"
    assert {"xterm", "ros2topic"} <= set(found)


def test_the_checker_catches_what_it_is_for(tmp_path: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    here = sys.modules[__name__]
    good = (lf.LAUNCH_DIR[0] / "sim_avoidance.launch.py").read_text(encoding="utf-8")
    teleop = (lf.LAUNCH_DIR[0] / "sim_teleop_record.launch.py").read_text(encoding="utf-8")
    demo = (lf.LAUNCH_DIR[0] / "demo_navigate.launch.py").read_text(encoding="utf-8")
    cases = {  # what: (file text, the test that must refuse it, the complaint)
        "parameter": (good.replace('"rule_base": value', '"rulebase": value'),
                      "names_only", "has no parameter 'rulebase'"),
        "type": (good.replace('value("lockstep", bool)', 'value("lockstep", str)'),
                 "names_only", "lockstep is bool"),
        "default": (good.replace('"world", default_value="rooms"', '"world", default_value=""'),
                    "names_only", "argument world"),
        "argument": (good.replace('value("rule_base", str)', 'value("rule_bass", str)'),
                     "names_only", "used"),
        "executable": (good.replace('executable="avoidance"', 'executable="avoid"'),
                       "names_only", "unknown executable"),
        "name": (good.replace('name="avoidance"', 'name="avoider"'), "names_only",
                 "node name must be"),
        "remap": (good.replace('output="screen", on_exit=end_launch,\n        parameters=['
                               'config("avoidance")',
                               'output="screen", on_exit=end_launch, remappings=[("cmdvel", '
                               '"x")],\n        parameters=[config("avoidance")'),
                  "names_only", "has no 'cmdvel'"),
        "on_exit": (good.replace('name="avoidance",\n        namespace=LaunchConfiguration('
                                 '"namespace"), output="screen", on_exit=end_launch,',
                                 'name="avoidance",\n        namespace=LaunchConfiguration('
                                 '"namespace"), output="screen",'),
                    "ends", "no on_exit"),
        "wall clock": (good.replace('"use_sim_time", default_value=LaunchConfiguration('
                                    '"lockstep")', '"use_sim_time", default_value="false"'),
                       "sim_time", "use_sim_time"),
        "include": (demo.replace('"sim_avoidance.launch.py"]))', '"sim_avoidance.launch.py"'
                                 '])), launch_arguments={"lockstep": "true"}.items()'),
                    "include", "passes lockstep a value of its own"),
    }
    tests = {"names_only": here.test_a_launch_file_names_only_what_exists,
             "ends": here.test_every_process_ends_the_launch_when_it_exits,
             "sim_time": here.test_use_sim_time_follows_lockstep,
             "include": here.test_an_include_passes_nothing_that_hides_an_argument}
    for original in LAUNCH_FILES:  # the includes resolve in the scratch folder too
        (tmp_path / original).write_text((lf.LAUNCH_DIR[0] / original).read_text())
    monkeypatch.setattr(lf, "LAUNCH_DIR", [tmp_path])
    try:
        for what, (text, test, complaint) in cases.items():
            assert text not in (good, demo), what
            name = f"bad_{what.replace(' ', '_')}.launch.py"
            (tmp_path / name).write_text(text, encoding="utf-8")
            parsed.cache_clear()
            with pytest.raises(AssertionError, match=complaint):
                tests[test](name)
        # a terminal no package.xml declares
        (tmp_path / "sim_teleop_record.launch.py").write_text(
            teleop.replace('TERMINAL = "xterm -e"', 'TERMINAL = "konsole -e"'))
        parsed.cache_clear()
        with pytest.raises(AssertionError, match=r"not an exec_depend: \['konsole'"):
            here.test_the_programs_the_launch_files_run_are_declared()
    finally:
        parsed.cache_clear()
