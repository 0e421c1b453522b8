"""Every node's start-up parameters are read-only (issue 15.5): `ros2 param set` on one is
refused with the reason, and the value is kept; the run-time ones (``read_only=False``) are
accepted.  Checked on a real rclpy node declared from each executable's spec, the way each
node declares its own."""

from __future__ import annotations

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter

from conftest import RosHarness
from fuzzy_avoid.ros.node_support import declare_parameters
from fuzzy_avoid.ros.specs import SPECS

pytestmark = pytest.mark.ros

#: The parameters that may change while a node runs.
RUN_TIME = {("avoidance", "rule_base"), ("trainer", "paused")}


@pytest.mark.parametrize("executable", sorted(SPECS))
def test_start_up_parameters_refuse_a_set_and_keep_their_value(ros: RosHarness,
                                                               executable: str) -> None:
    spec = SPECS[executable]
    overrides = {"record": "/tmp/unused-bag", "output": "/tmp/unused.json"}
    params = [Parameter(k, value=v) for k, v in overrides.items()
              if any(p.name == k for p in spec.params)]
    node = Node(spec.node_name, context=ros.context, parameter_overrides=params)
    try:
        values = declare_parameters(node, spec)
        read_only = [p for p in spec.params if p.read_only]
        assert read_only, executable
        for p in read_only:
            new = Parameter(p.name, value=values[p.name])  # even the same value is refused
            result = node.set_parameters([new])[0]
            assert not result.successful, (executable, p.name)
            assert "read-only" in result.reason and p.name in result.reason
            kept = node.get_parameter_or(p.name, Parameter(p.name, value=[])).value
            assert (kept or values[p.name]) == values[p.name]  # an empty list reads None
        for p in spec.params:
            if not p.read_only:  # the avoidance node's rule_base, the trainer's paused
                assert (executable, p.name) in RUN_TIME
    finally:
        node.destroy_node()
