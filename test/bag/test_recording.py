"""The recorder's topic table and QoS rules (bag.recording), without DDS."""

from __future__ import annotations

from fuzzy_avoid.bag.metadata import qos_profile_dict
from fuzzy_avoid.bag.recording import RECORD_DEPTH, TopicTable, adapted_qos


def test_qos_is_reliable_or_latched_only_if_every_publisher_is() -> None:
    reliable = qos_profile_dict(reliability="reliable", durability="volatile")
    best = qos_profile_dict(reliability="best_effort", durability="volatile")
    latched = qos_profile_dict(reliability="reliable", durability="transient_local")
    assert adapted_qos([reliable, reliable])["reliability"] == "reliable"
    assert adapted_qos([reliable, best])["reliability"] == "best_effort"
    assert adapted_qos([latched])["durability"] == "transient_local"
    assert adapted_qos([latched, reliable])["durability"] == "volatile"
    assert adapted_qos([])["reliability"] == "best_effort"
    assert adapted_qos([reliable])["depth"] == RECORD_DEPTH


def test_a_topic_both_recorded_and_decoded_is_one_subscription() -> None:
    table = TopicTable()
    table.record(["/sonar/s01", "/cmd_vel"])
    seen: list[object] = []
    table.decode("/sonar/s01", "sensor_msgs/msg/Range", lambda m, t: seen.append(m))
    assert sorted(t.name for t in table.pending()) == ["/cmd_vel", "/sonar/s01"]
    topic = table.topics["/sonar/s01"]
    plan = table.plan(topic, ["sensor_msgs/msg/Range"])
    assert plan.msgtype == "sensor_msgs/msg/Range" and plan.decode and not plan.warnings
    table.subscribed(topic, plan.msgtype)
    assert [t.name for t in table.pending()] == ["/cmd_vel"]
    assert table.missing_recorded(lambda t: True) == ["/cmd_vel"]


def test_a_decoded_topic_of_the_wrong_type_is_only_recorded_and_warned_once() -> None:
    table = TopicTable()
    table.record(["/odom"])
    table.decode("/odom", "nav_msgs/msg/Odometry", lambda m, t: None)
    topic = table.topics["/odom"]
    plan = table.plan(topic, ["geometry_msgs/msg/PoseStamped"])
    assert plan.msgtype == "geometry_msgs/msg/PoseStamped" and not plan.decode
    assert len(plan.warnings) == 1 and "expected nav_msgs/msg/Odometry" in plan.warnings[0]
    assert table.plan(topic, ["geometry_msgs/msg/PoseStamped"]).warnings == ()
    # decoded only (not recorded) and of the wrong type: not subscribed at all
    table.decode("/bumper", "sensor_msgs/msg/Range", lambda m, t: None)
    plan = table.plan(table.topics["/bumper"], ["std_msgs/msg/Bool"])
    assert plan.msgtype is None


def test_several_types_take_the_first_in_order_with_a_warning() -> None:
    table = TopicTable()
    table.record(["/x"])
    plan = table.plan(table.topics["/x"], ["b/msg/B", "a/msg/A", "b/msg/B"])
    assert plan.msgtype == "a/msg/A" and "several types" in plan.warnings[0]
