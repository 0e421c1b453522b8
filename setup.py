"""Build script for the `fuzzy_avoid` ROS 2 package (ament_python).

One ROS package holding three Python packages: `fuzzy_avoid` (the method and its nodes),
`sim_node` (the simulator) and `teleop` (keyboard teleop, recorder, demonstrator).

`ros2 run fuzzy_avoid EXE` runs `PREFIX/lib/fuzzy_avoid/EXE`.  The four executables are
small shell wrappers installed as data files, so the contract holds both for
`colcon build` (prefix = the package's install space) and for `pip install` into a venv
(prefix = the venv; pip ignores setup.cfg's script directories but keeps the executable
bit of data files).
"""

import re
from pathlib import Path

from setuptools import find_packages, setup

try:  # setuptools >= 64 (PEP 660 editable installs)
    from setuptools.command.editable_wheel import editable_wheel
except ImportError:  # pragma: no cover - older setuptools: legacy `develop`, no wheel
    editable_wheel = None

PACKAGE = "fuzzy_avoid"
HERE = Path(__file__).resolve().parent
VERSION = re.search(
    r'^__version__ = "([^"]+)"', (HERE / PACKAGE / "__init__.py").read_text(), re.M
).group(1)  # type: ignore[union-attr]

NODE_EXECUTABLES = ["sim_node", "teleop", "trainer", "avoidance"]

#: The test suite's requirements (colcon: test_install builds the package with it).
TEST_REQUIRES = [
    "pytest>=8,<10",
    "colcon-core>=0.17,<1",
    "colcon-ros>=0.5,<1",
    "colcon-python-setup-py>=0.2.8,<1",
]


def _bag_data_files() -> list[tuple[str, list[str]]]:
    """Shipped demonstration bags, installed under share/fuzzy_avoid/bags/NAME/."""
    out: list[tuple[str, list[str]]] = []
    bags = HERE / "bags"
    for bag_dir in sorted(p for p in bags.iterdir() if p.is_dir()) if bags.is_dir() else []:
        files = sorted(str(f.relative_to(HERE)) for f in bag_dir.iterdir() if f.is_file())
        if files:
            out.append((f"share/{PACKAGE}/bags/{bag_dir.name}", files))
    if (bags / "README.md").is_file():
        out.append((f"share/{PACKAGE}/bags", ["bags/README.md"]))
    return out


def _share_files(folder: str, pattern: str) -> list[tuple[str, list[str]]]:
    """Files of ``folder`` matching ``pattern``, installed under share/fuzzy_avoid/FOLDER/
    (the launch files and parameter files that `ros2 launch` and launch_ros look up)."""
    files = sorted(str(f.relative_to(HERE)) for f in (HERE / folder).glob(pattern) if f.is_file())
    return [(f"share/{PACKAGE}/{folder}", files)] if files else []


def _cmdclass() -> dict[str, type]:
    """`pip install -e` must also install the data files (ament marker, executables).

    setuptools' editable_wheel asks the distribution for ``has_data()``, which does not
    exist (it is ``has_data_files()``), so it silently skips data_files; do it here.
    """
    if editable_wheel is None:
        return {}

    class EditableWheelWithData(editable_wheel):  # type: ignore[misc,valid-type]
        def _run_install(self, category: str) -> None:
            if category == "data":
                if self.distribution.has_data_files():
                    self.run_command("install_data")
                return
            super()._run_install(category)

    return {"editable_wheel": EditableWheelWithData}


setup(
    name=PACKAGE,
    cmdclass=_cmdclass(),
    version=VERSION,
    description="Fuzzy obstacle avoidance learned by supervised + reinforcement learning",
    long_description=(HERE / "README.md").read_text(encoding="utf-8"),
    long_description_content_type="text/markdown",
    license="Apache-2.0",
    python_requires=">=3.11",
    packages=find_packages(
        include=[PACKAGE, f"{PACKAGE}.*", "sim_node", "sim_node.*", "teleop", "teleop.*"]
    ),
    package_data={
        PACKAGE: ["data/*.json", "data/baselines/*.json", "data/baselines/README.md", "py.typed"],
        "sim_node": ["worlds/*.yaml", "py.typed"],
        "teleop": ["py.typed"],
    },
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"lib/{PACKAGE}", [f"scripts/{exe}" for exe in NODE_EXECUTABLES]),
        *_share_files("launch", "*.launch.py"),
        *_share_files("config", "*.yaml"),
        *_bag_data_files(),
    ],
    install_requires=[
        "ros-jazzy-rclpy[fastrtps]>=7.1,<8",
        "ros-jazzy-common-interfaces>=5.3,<6",
        "numpy>=1.26,<3",  # .ci/run tests both ends: 1.26 (dev venv) and a plain install's 2.x
        "mcap>=1.2,<2",
        "rosbags>=0.10,<0.12",
        "PyYAML>=6.0,<7",
        # chunk (de)compression when reading never-closed MCAP bags ourselves
        "lz4>=4,<5",
        "backports.zstd>=1,<2; python_version < '3.14'",
        "matplotlib>=3.8,<4",
        # the demo and benchmarks pick a free ROS_DOMAIN_ID with it
        "ros-jazzy-domain-coordinator>=0.12,<1",
    ],
    extras_require={
        # What the suite needs: `pip install '.[test]'` runs it on the numpy a user gets.
        "test": TEST_REQUIRES,
        # Lint, types and the FLL cross-check.  pyfuzzylite (8.x) requires numpy < 2, so a
        # dev venv runs the suite on the oldest numpy supported; .ci/run covers both ends.
        "dev": [
            *TEST_REQUIRES,
            "ruff>=0.6,<1",
            "mypy>=1.10,<3",
            "types-PyYAML>=6.0,<7",
            "pyfuzzylite>=8,<9",  # checks that FLL exports compute what infer() does
        ],
    },
    entry_points={"console_scripts": ["fuzzy-avoid = fuzzy_avoid.cli:main"]},
    zip_safe=False,
)
