"""package.xml and setup.py agree with each other and with the code."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from conftest import REPO
from fuzzy_avoid import __version__

ROOT = ET.parse(REPO / "package.xml").getroot()


def test_package_xml_is_format_3_ament_python() -> None:
    assert ROOT.get("format") == "3"
    assert ROOT.findtext("name") == "fuzzy_avoid"
    assert ROOT.findtext("version") == __version__
    assert ROOT.findtext("export/build_type") == "ament_python"
    assert "python3-pytest" in {e.text for e in ROOT.findall("test_depend")}


def test_every_ros_package_the_code_imports_is_an_exec_depend() -> None:
    exec_depends = {e.text for e in ROOT.findall("exec_depend")}
    used: set[str] = set()
    pattern = re.compile(
        r"^\s*(?:from|import)\s+(rclpy|ament_index_python|\w+_(?:msgs|srvs|interfaces))\b", re.M
    )
    for pkg in ("fuzzy_avoid", "sim_node", "teleop"):
        for path in Path(REPO, pkg).rglob("*.py"):
            used.update(pattern.findall(path.read_text()))
    missing = used - exec_depends
    assert not missing, f"imported but not <exec_depend> in package.xml: {sorted(missing)}"


def test_resource_marker_and_executables_exist() -> None:
    assert (REPO / "resource" / "fuzzy_avoid").is_file()
    for name in ("sim_node", "teleop", "trainer", "avoidance"):
        assert (REPO / "scripts" / name).stat().st_mode & 0o111, f"scripts/{name} not executable"


def _install_requires() -> list[str]:
    """setup.py's install_requires, read from its source (setup.py cannot be imported)."""
    import ast

    tree = ast.parse((REPO / "setup.py").read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "install_requires":
            return list(ast.literal_eval(node.value))
    raise AssertionError("setup.py has no install_requires")


def _name(requirement: str) -> str:
    """PEP 503 normalised project name of a requirement string."""
    head = re.split(r"[\s<>=!~;\[]", requirement.strip(), maxsplit=1)[0]
    return re.sub(r"[-_.]+", "-", head).lower()


PACKAGE_XML = (REPO / "package.xml").read_text(encoding="utf-8")
#: <exec_depend>KEY</exec_depend>  <!-- pip: NAME -->
MAPPED = re.findall(r"<exec_depend>([^<]+)</exec_depend>\s*<!--\s*pip:\s*([\w.\-]+)\s*-->",
                    PACKAGE_XML)
#: <!-- pip only: NAME (why, and the pip command) -->
PIP_ONLY = re.findall(r"<!--\s*pip only:\s*([\w.\-]+)\s*\(([^)]*)\)", PACKAGE_XML)


def test_every_install_requires_entry_is_accounted_for_in_package_xml() -> None:
    required = {_name(r) for r in _install_requires()}
    mapped = {_name(pip) for _, pip in MAPPED}
    pip_only = {_name(pip) for pip, _ in PIP_ONLY}
    assert len(required) >= 8
    assert required - mapped - pip_only == set(), "install_requires entries package.xml " \
        "does not account for (give the rosdep key with a 'pip:' comment, or 'pip only:')"
    assert (mapped | pip_only) - required == set(), "package.xml names pip requirements " \
        "setup.py does not have"
    assert mapped & pip_only == set()
    for pip, why in PIP_ONLY:  # each says why there is no key and how to install it
        assert "no rosdep key" in why and "pip install" in why, pip


def test_every_exec_depend_is_a_rosdep_key() -> None:
    exec_depends = [e.text for e in ROOT.findall("exec_depend")]
    assert len(exec_depends) == len(set(exec_depends))
    for key in exec_depends:
        assert key is not None and re.fullmatch(r"python3-[a-z0-9.\-]+|[a-z][a-z0-9_]*", key), key
    # a system Python library comes with its pip requirement, so a pip install has it too
    mapped_keys = {key for key, _ in MAPPED}
    assert [k for k in exec_depends if k and k.startswith("python3-")
            and k not in mapped_keys] == []
    # every mapping names a real element, not a stray comment
    assert mapped_keys <= set(exec_depends)
    assert {"python3-numpy", "python3-yaml", "python3-matplotlib"} <= mapped_keys


def test_what_the_launch_files_import_is_an_exec_depend() -> None:
    import ast

    exec_depends = {e.text for e in ROOT.findall("exec_depend")}
    used: set[str] = set()
    for path in sorted((REPO / "launch").glob("*.launch.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module:
                used.add(node.module.split(".")[0])
    assert used >= {"launch", "launch_ros"}
    assert used - exec_depends == set()
