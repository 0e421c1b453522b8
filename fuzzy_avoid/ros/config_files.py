"""The shipped parameter files, ``config/NODE.yaml``, generated from the specs (ROS-free).

Each file holds every parameter of one executable with its default and description, in
the form rcl reads with ``--params-file``::

    /**/sim_node:
      ros__parameters:
        world: 'rooms'

The key ``/**/sim_node`` matches the node named ``sim_node`` in any namespace (a bare
``sim_node:`` key would match ``/sim_node`` only, and a namespaced node would silently
ignore the file).  Strings are quoted, so a value such as ``'1'`` or ``'true'`` stays a
string; doubles always carry a decimal point, so rcl types them as doubles; an empty list is
written ``[]``, which rcl passes as "not set" and the nodes read as empty.

``python -m fuzzy_avoid.ros.config_files [--check] [DIR]`` writes the files into DIR
(default ``config``) or, with ``--check``, exits 1 naming every file that differs; a test
regenerates them and compares, so they cannot drift from :mod:`fuzzy_avoid.ros.specs`.
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from collections.abc import Sequence
from pathlib import Path

from fuzzy_avoid.ros.params import NodeSpec, Param
from fuzzy_avoid.ros.specs import SPECS

#: The namespace wildcard of every node key (see the module docstring).
NODE_KEY_PREFIX = "/**/"


def yaml_scalar(value: object) -> str:
    """One parameter value as rcl's YAML parser types it like the spec's default."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        text = repr(value)
        if "e" in text and "." not in text.split("e")[0]:
            mantissa, exponent = text.split("e")
            text = f"{mantissa}.0e{exponent}"
        elif "." not in text and "e" not in text:
            text += ".0"
        return text
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    raise TypeError(f"no YAML form for {value!r}")


def _param_lines(p: Param) -> list[str]:
    text = p.description + (f" One of: {', '.join(p.choices)}." if p.choices else "")
    if p.range_text():
        text += f" Range {p.range_text()}."
    if not p.read_only:
        text += " Can be changed while the node runs."
    lines = [f"    # {line}" for line in textwrap.wrap(text, 84, break_on_hyphens=False)]
    if isinstance(p.default, list):
        if p.default:
            lines.append(f"    {p.name}:")
            lines += [f"      - {yaml_scalar(item)}" for item in p.default]
        else:
            lines.append(f"    {p.name}: []")
    else:
        lines.append(f"    {p.name}: {yaml_scalar(p.default)}")
    return lines


def params_yaml(spec: NodeSpec) -> str:
    """The text of ``config/<executable>.yaml`` for ``spec``."""
    head = [
        f"# {spec.executable} -- {spec.summary}",
        "# Every parameter with its default. Generated from fuzzy_avoid/ros/specs.py by",
        "# `python -m fuzzy_avoid.ros.config_files`: edit a copy, not this file. Use it with",
        f"#   ros2 run fuzzy_avoid {spec.executable} --ros-args --params-file FILE",
        f"# or as a launch file's parameters; `{spec.executable} --help` says the same.",
        f"{NODE_KEY_PREFIX}{spec.node_name}:",
        "  ros__parameters:",
    ]
    body: list[str] = []
    for p in spec.params:
        body += _param_lines(p)
    return "\n".join(head + body) + "\n"


def config_files() -> dict[str, str]:
    """File name -> text of every shipped parameter file."""
    return {f"{exe}.yaml": params_yaml(spec) for exe, spec in SPECS.items()}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m fuzzy_avoid.ros.config_files",
        description="Write (or --check) the parameter files generated from the node specs.")
    parser.add_argument("directory", nargs="?", default="config", type=Path)
    parser.add_argument("--check", action="store_true",
                        help="change nothing; exit 1 if a file is missing or differs")
    args = parser.parse_args(argv)
    stale = []
    for name, text in config_files().items():
        path = args.directory / name
        current = path.read_text(encoding="utf-8") if path.is_file() else None
        if current == text:
            continue
        stale.append(str(path))
        if not args.check:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
    if args.check and stale:
        sys.stderr.write("out of date (run `python -m fuzzy_avoid.ros.config_files`): "
                         + ", ".join(stale) + "\n")
        return 1
    for path in stale:
        sys.stdout.write(f"wrote {path}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
