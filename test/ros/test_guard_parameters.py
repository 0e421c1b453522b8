"""The guard's parameters as the avoidance node declares them (ROS-free: the spec alone)."""

from __future__ import annotations

from dataclasses import fields

import pytest

from fuzzy_avoid.core.safety import GUARD_OFF, SafetyParams
from fuzzy_avoid.core.sonar_filter import FilterParams
from fuzzy_avoid.errors import ParameterError
from fuzzy_avoid.ros.params import coerce, help_text
from fuzzy_avoid.ros.specs import AVOIDANCE, SAFETY_PARAMS


def _defaults() -> dict[str, object]:
    return {p.name: p.default for p in AVOIDANCE.params}


def test_every_guard_parameter_is_a_node_parameter() -> None:
    """Each field of SafetyParams and FilterParams but the shared time_step is a
    safety.<name> parameter with its default -- a new field cannot be forgotten."""
    names = {p.name for p in SAFETY_PARAMS}
    safety = {f"safety.{f.name}" for f in fields(SafetyParams) if f.name != "time_step"}
    filters = {f"safety.filter_{f.name}" for f in fields(FilterParams) if f.name != "time_step"}
    assert names == safety | filters
    for p in SAFETY_PARAMS:
        field = p.name.removeprefix("safety.")
        default = getattr(SafetyParams(), field, None)
        if default is None:
            default = getattr(FilterParams(), field.removeprefix("filter_"))
        assert p.default == default, p.name
        assert coerce(p, p.default) == p.default
    assert set(names) <= {p.name for p in AVOIDANCE.params}


def test_help_gives_every_guard_parameter_with_its_range() -> None:
    text = help_text(AVOIDANCE)
    for p in SAFETY_PARAMS:
        assert f"  {p.name} (" in text
        if p.range_text():
            assert f"Range {p.range_text()}." in text.replace("\n      ", " ")


def test_the_node_builds_its_guard_from_the_parameters() -> None:
    from fuzzy_avoid.ros.avoidance_node import guard_config, refuse_renamed

    values = _defaults() | {"safety.memory_steps": 2, "safety.filter_window": 3,
                            "time_step": 0.25}
    cfg = guard_config(values)
    assert cfg.safety is not None and cfg.filter is not None
    assert (cfg.safety.memory_steps, cfg.safety.time_step) == (2, 0.25)
    assert (cfg.filter.window, cfg.filter.time_step) == (3, 0.25)
    assert guard_config(values | {"safety": False}) is GUARD_OFF
    with pytest.raises(ParameterError, match="turn_step"):
        guard_config(values | {"safety.turn_step": 0.5, "safety.max_steer": 0.2})
    with pytest.raises(ParameterError, match="'time_to_contact' is now"):
        refuse_renamed({"time_to_contact": 2.0})
    refuse_renamed({"safety.time_to_contact": 2.0})
