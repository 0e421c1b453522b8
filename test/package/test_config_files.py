"""The shipped parameter files (config/*.yaml): generated from the specs, read by the real
rcl parser into exactly the specs' defaults, and accepted by every executable."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from conftest import REPO, ProcessLauncher, RosHarness, exe
from fuzzy_avoid.ros.config_files import config_files, main, yaml_scalar
from fuzzy_avoid.ros.params import NodeSpec
from fuzzy_avoid.ros.specs import SPECS

CONFIG = REPO / "config"


def test_the_shipped_files_are_the_generated_ones() -> None:
    generated = config_files()
    assert sorted(generated) == sorted(p.name for p in CONFIG.glob("*.yaml"))
    assert sorted(generated) == sorted(f"{exe}.yaml" for exe in SPECS)
    for name, text in generated.items():
        assert (CONFIG / name).read_text(encoding="utf-8") == text, (
            f"config/{name} is stale: run `python -m fuzzy_avoid.ros.config_files`")


def test_the_generator_writes_and_checks(tmp_path: Path) -> None:
    assert main(["--check", str(tmp_path)]) == 1  # nothing there yet
    assert main([str(tmp_path)]) == 0
    assert main(["--check", str(tmp_path)]) == 0
    (tmp_path / "sim_node.yaml").write_text("stale\n")
    assert main(["--check", str(tmp_path)]) == 1


def test_scalars_keep_their_types() -> None:
    assert yaml_scalar(True) == "true" and yaml_scalar(3) == "3"
    assert yaml_scalar(1.0) == "1.0" and yaml_scalar(1e-06) == "1.0e-06"
    assert yaml_scalar(1e20) == "1.0e+20" and yaml_scalar(0.3) == "0.3"
    assert yaml_scalar("it's") == "'it''s'" and yaml_scalar("true") == "'true'"


def _overrides(ros_domain: int, path: Path, node_name: str, namespace: str,
               extra: list[str] | None = None) -> tuple[Any, Any]:
    """A node whose parameter overrides rcl parsed from ``path`` (and ``extra`` args)."""
    import rclpy
    from rclpy.node import Node

    context = rclpy.Context()
    rclpy.init(args=["probe", "--ros-args", "--params-file", str(path), *(extra or [])],
               context=context, domain_id=ros_domain)
    node = Node(node_name, namespace=namespace, context=context)
    return context, node


def _expected_type(value: object) -> str:
    if isinstance(value, bool):
        return "BOOL"
    if isinstance(value, int):
        return "INTEGER"
    if isinstance(value, float):
        return "DOUBLE"
    if isinstance(value, list):
        return "STRING_ARRAY" if value else "NOT_SET"  # rcl: an empty list is "not set"
    return "STRING"


@pytest.mark.ros
@pytest.mark.parametrize("executable", sorted(SPECS))
@pytest.mark.parametrize("namespace", ["/", "/robot1"])
def test_rcl_reads_every_default_with_its_type(ros_domain: int, executable: str,
                                               namespace: str) -> None:
    import rclpy

    from fuzzy_avoid.ros.node_support import declare_parameters, warn_unknown_parameters

    spec: NodeSpec = SPECS[executable]
    required = {"trainer": ["-p", "output:=/tmp/never-written.json"]}.get(executable, [])
    context, node = _overrides(ros_domain, CONFIG / f"{executable}.yaml", spec.node_name,
                               namespace, required)
    try:
        got = node._parameter_overrides
        assert sorted(got) == sorted(p.name for p in spec.params)
        for p in spec.params:
            assert got[p.name].type_.name == _expected_type(p.default), p.name
            if p.default != [] and not (executable == "trainer" and p.name == "output"):
                assert got[p.name].value == p.default, p.name
        values = declare_parameters(node, spec)
        assert warn_unknown_parameters(node, spec) == []
        for p in spec.params:
            if not (executable == "trainer" and p.name == "output"):
                assert values[p.name] == p.default, p.name
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


@pytest.mark.ros
def test_a_node_of_another_name_ignores_the_file(ros_domain: int) -> None:
    # the key is the node's name (any namespace): a renamed node must be given its own
    import rclpy

    context, node = _overrides(ros_domain, CONFIG / "sim_node.yaml", "sim2", "/")
    try:
        assert node._parameter_overrides == {}
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


@pytest.mark.ros
def test_every_executable_starts_with_its_shipped_file(
        ros: RosHarness, procs: ProcessLauncher, tmp_path: Path) -> None:
    def argv(executable: str, *params: str) -> list[str]:
        args = [*exe(executable), "--ros-args", "--params-file",
                str(CONFIG / f"{executable}.yaml")]
        for p in params:
            args += ["-p", p]
        return args

    sim = procs.start(argv("sim_node", "lockstep:=true"), name="sim_node")
    teleop = procs.start(argv("teleop", "source:=demonstrator", "max_steps:=5",
                              "screen:=false"), name="teleop")
    assert teleop.wait(timeout=180) == 0, teleop.output()
    rule_base = tmp_path / "rb.json"
    trainer = procs.start(argv("trainer", f"output:={rule_base}", "rl_steps:=0"),
                          name="trainer")
    assert trainer.wait(timeout=180) == 0, trainer.output()
    assert rule_base.is_file()
    avoidance = procs.start(argv("avoidance"), name="avoidance")
    probe = ros.node("config_probe")

    def avoidance_commands() -> bool:
        return any(i.node_name == "avoidance"
                   for i in probe.get_publishers_info_by_topic("/cmd_vel"))

    ros.spin_until(avoidance_commands, timeout=60, what="the avoidance node on cmd_vel")
    for proc in (sim, teleop, trainer, avoidance):
        out, err = proc.output()
        assert "unknown parameter" not in out + err, proc.name
        assert "error" not in err.lower(), (proc.name, err)
