"""The shipped launch files read as Python source, and the `ros2 launch` recipes of the docs
(no test functions here).

launch and launch_ros are not on PyPI, so the static checks (test/package/
test_launch_files.py, test_launch_recipes.py) parse the files: what each declares (argument
-> default), uses, starts (Node, ExecuteProcess) and includes.  A recipe is a command line
``ros2 launch fuzzy_avoid FILE NAME:=VALUE ...`` as a user copies it from a launch file's
docstring, docs/ros.md or the README.
"""

from __future__ import annotations

import ast
import re
import shlex
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import yaml

from fuzzy_avoid.core.interfaces import SONAR_TOPICS
from fuzzy_avoid.errors import ParameterError
from fuzzy_avoid.ros.params import NodeSpec, Param, coerce
from fuzzy_avoid.ros.specs import SPECS

REPO = Path(__file__).resolve().parents[2]
#: Where the checks read launch files from (a test of the checker points it elsewhere).
LAUNCH_DIR = [REPO / "launch"]


def launch_files() -> list[str]:
    return sorted(p.name for p in LAUNCH_DIR[0].glob("*.launch.py"))


@dataclass(frozen=True)
class Default:
    """A launch argument's default: literal text, or the value of another argument."""

    text: str | None = None
    argument: str | None = None


@dataclass
class Parsed:
    """What one launch file declares, uses, starts and includes."""

    name: str
    tree: ast.Module
    declared: dict[str, Default | None] = field(default_factory=dict)  # None: required
    used: set[str] = field(default_factory=set)
    nodes: list[ast.Call] = field(default_factory=list)
    processes: list[ast.Call] = field(default_factory=list)
    includes: list[ast.Call] = field(default_factory=list)
    constants: dict[str, str] = field(default_factory=dict)  # module-level NAME = "text"

    @property
    def docstring(self) -> str:
        return ast.get_docstring(self.tree) or ""

    def included(self) -> list[str]:
        """The launch files this one includes (by file name)."""
        out = []
        for inc in self.includes:
            names = [c for c in (const(e) for e in ast.walk(inc))
                     if isinstance(c, str) and c.endswith(".launch.py")]
            assert len(names) == 1, f"{self.name}: an include names {names}"
            out.append(names[0])
        return out


def call_name(node: ast.AST) -> str | None:
    if isinstance(node, ast.Call):
        f = node.func
        return f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
    return None


def kw(call: ast.Call, name: str) -> ast.expr | None:
    return next((k.value for k in call.keywords if k.arg == name), None)


def const(node: ast.AST | None) -> Any:
    return node.value if isinstance(node, ast.Constant) else None




def _default(name: str, arg: str, node: ast.expr | None) -> Default | None:
    if node is None:
        return None
    if isinstance(const(node), str):
        return Default(text=const(node))
    if call_name(node) == "LaunchConfiguration":
        assert isinstance(node, ast.Call)
        return Default(argument=const(node.args[0]))
    raise AssertionError(f"{name}: the default of {arg!r} must be literal text or "
                         "LaunchConfiguration(NAME)")


@cache
def parsed(name: str) -> Parsed:
    tree = ast.parse((LAUNCH_DIR[0] / name).read_text(encoding="utf-8"), filename=name)
    out = Parsed(name, tree)
    for stmt in tree.body:
        if isinstance(stmt, ast.Assign) and isinstance(const(stmt.value), str):
            for target in stmt.targets:
                if isinstance(target, ast.Name):
                    out.constants[target.id] = const(stmt.value)
    for node in ast.walk(tree):
        call = call_name(node)
        if not isinstance(node, ast.Call):
            continue
        if call == "DeclareLaunchArgument":
            arg = const(node.args[0])
            assert isinstance(arg, str), f"{name}: a launch argument's name must be literal"
            out.declared[arg] = _default(name, arg, kw(node, "default_value"))
            assert isinstance(const(kw(node, "description")), str), (name, arg)
        elif call in ("LaunchConfiguration", "value") and isinstance(const(node.args[0]), str):
            out.used.add(const(node.args[0]))  # (the helper value() wraps one)
        elif call == "Node":
            out.nodes.append(node)
        elif call == "ExecuteProcess":
            out.processes.append(node)
        elif call == "IncludeLaunchDescription":
            out.includes.append(node)
    return out


def closure(name: str) -> dict[str, Default | None]:
    """Every argument `ros2 launch NAME --show-args` lists, with the default in force: the
    file's own declarations first, then those of what it includes (the first wins)."""
    out = dict(parsed(name).declared)
    for inc in parsed(name).included():
        for arg, default in closure(inc).items():
            out.setdefault(arg, default)
    return out


#: Parameters every node has besides its spec's.
BUILT_IN = {"use_sim_time": Param("use_sim_time", False, "")}
KINDS = {"str": str, "bool": bool, "int": int, "float": float}


def spec_names(spec: NodeSpec) -> set[str]:
    """The topic and service names of a spec's interfaces ("pub  odom  nav_msgs/...")."""
    names: set[str] = set()
    for line in spec.interfaces:
        for tok in line.split()[1:]:
            if "/msg/" in tok or "/srv/" in tok:
                break
            if tok == ".." or tok.startswith("<"):
                continue
            names.add(tok)
        if "sonar/s01" in names and "sonar/s24" in names:
            names.update(SONAR_TOPICS)
    return names


def _as_parameter(text: str, kind: type | None) -> Any:
    """A launch argument's text as launch_ros turns it into a parameter value."""
    return text if kind is str else yaml.safe_load(text)


def check_value(where: str, param: Param, text: str, kind: type | None) -> None:
    """``text`` given to ``param`` is a value the node accepts."""
    if param.name == "frame_prefix" and text in ("auto", "none"):
        return  # resolved by the launch file (NAMESPACE/ or nothing)
    try:
        coerce(param, _as_parameter(text, kind))
    except ParameterError as exc:
        if param.name in ("output", "record"):
            return  # required: the launch argument has no usable default on purpose
        raise AssertionError(f"{where}: {exc}") from None


def default_text(arguments: dict[str, Default | None], arg: str) -> str | None:
    """The text an argument has by default (following a default that names another)."""
    default = arguments.get(arg)
    seen = set()
    while default is not None and default.argument is not None:
        assert default.argument not in seen, f"{arg}: defaults go round in a circle"
        seen.add(default.argument)
        default = arguments.get(default.argument)
    return None if default is None else default.text


def node_parameters(p: Parsed) -> list[tuple[NodeSpec, Param, str, type | None]]:
    """(spec, parameter, launch argument, kind) for every parameter a Node takes from an
    argument (``value(argument, kind)``, or ``frame(name)`` for the frame prefix); checks
    the rest of each Node on the way."""
    found = []
    for call in p.nodes:
        where = f"{p.name}:{call.lineno}"
        assert const(kw(call, "package")) == "fuzzy_avoid", where
        executable = const(kw(call, "executable"))
        assert executable in SPECS, f"{where}: unknown executable {executable!r}"
        spec = SPECS[executable]
        # the config file's key is the node name: a renamed node would ignore its file
        assert const(kw(call, "name")) == spec.node_name, \
            f"{where}: the node name must be {spec.node_name!r}"
        params = kw(call, "parameters")
        assert isinstance(params, ast.List), where
        configs = [const(e.args[0]) for e in params.elts
                   if isinstance(e, ast.Call) and call_name(e) == "config"]
        assert configs == [executable], f"{where}: must load config/{executable}.yaml"
        assert (REPO / "config" / f"{executable}.yaml").is_file()
        known = {q.name: q for q in spec.params} | BUILT_IN
        for element in params.elts:
            if not isinstance(element, ast.Dict):
                continue
            for key, val in zip(element.keys, element.values, strict=True):
                name = const(key)
                assert name in known, f"{where}: {executable} has no parameter {name!r}"
                default = known[name].default
                expected = None if isinstance(default, list) else type(default)
                assert isinstance(val, ast.Call) and call_name(val) in ("value", "frame"), \
                    f"{where}: {name}: use value(arg, kind) or frame(name)"
                if call_name(val) == "frame":
                    assert expected is str, f"{where}: {name} is not a frame id"
                    found.append((spec, known[name], "frame_prefix", str))
                    continue
                kind_node = val.args[1] if len(val.args) > 1 else None
                kind = KINDS[kind_node.id] if isinstance(kind_node, ast.Name) else None
                assert kind is expected, f"{where}: {name} is {type(default).__name__}"
                found.append((spec, known[name], const(val.args[0]), kind))
        remaps = kw(call, "remappings")
        if remaps is not None:
            assert isinstance(remaps, ast.List), where
            for pair in remaps.elts:
                assert isinstance(pair, ast.Tuple), where
                source = const(pair.elts[0])
                assert source in spec_names(spec), f"{where}: {executable} has no {source!r}"
    return found


def malformed(argument: str) -> bool:
    """ros2launch's own rule (ros2launch.api.parse_launch_arguments): NAME:=VALUE with a
    name and a non-empty value."""
    count = argument.count(":=")
    return count == 0 or argument.startswith(":=") or (count == 1 and argument.endswith(":="))


@dataclass(frozen=True)
class Recipe:
    """One `ros2 launch fuzzy_avoid FILE ...` command line of the docs."""

    where: str
    file: str
    arguments: tuple[str, ...]


_COMMAND = re.compile(r"^\s*(ros2 launch fuzzy_avoid \S+\.launch\.py(?:.*\\\n)*.*)$", re.M)


def recipes_in(text: str, where: str) -> list[Recipe]:
    """Every command line starting with `ros2 launch fuzzy_avoid FILE` (continued lines
    ending in a backslash joined), split as a POSIX shell would."""
    out = []
    for match in _COMMAND.finditer(text):
        words = shlex.split(match.group(1).replace("\\\n", " "), comments=True)
        out.append(Recipe(where, words[3], tuple(words[4:])))
    return out


def all_recipes() -> list[Recipe]:
    """The recipes of every launch file's docstring, docs/ros.md and the README."""
    found = []
    for name in launch_files():
        found += recipes_in(parsed(name).docstring, f"launch/{name}")
    for doc in ("docs/ros.md", "README.md"):
        found += recipes_in((REPO / doc).read_text(encoding="utf-8"), doc)
    return found


__all__ = ["LAUNCH_DIR", "Default", "Parsed", "Recipe", "all_recipes", "call_name",
           "check_value", "closure", "const", "default_text", "kw", "launch_files", "malformed",
           "node_parameters", "parsed", "recipes_in", "spec_names"]
