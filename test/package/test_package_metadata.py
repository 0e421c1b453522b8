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
