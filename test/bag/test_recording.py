"""The recorder's topic table and QoS rules (bag.recording), without DDS."""

from __future__ import annotations

from fuzzy_avoid.bag.metadata import qos_profile_dict
from fuzzy_avoid.bag.recording import RECORD_DEPTH, LogClock, TopicTable, adapted_qos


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


# ----------------------------------------------------------------------------- LogClock


def test_without_a_clock_log_times_are_the_receive_times() -> None:
    clock = LogClock()
    assert [clock.log_time(t, clock_present=False) for t in (10, 5, 30)] == [10, 5, 30]
    assert clock.mode == "wall"
    clock.clock(1_000, 40)  # a clock that appears later does not change the bag's mode
    assert clock.log_time(50, clock_present=True) == 50 and clock.mode == "wall"


def test_on_sim_time_a_step_keeps_its_arrival_order_and_the_clock_span() -> None:
    clock = LogClock()
    step = 300_000_000  # dT = 0.3 s of sim time, stepped every 2 ms of wall time
    clock.clock(step, 1_000_000)
    times = []
    for k in range(1, 4):
        wall = 1_000_000 + (k - 1) * 2_000_000
        clock.clock(k * step, wall)
        times += [clock.log_time(wall + 10 + i, clock_present=True) for i in range(3)]
    assert clock.mode == "sim"
    assert times == sorted(times) and len(set(times)) == len(times)  # strictly increasing
    assert all(abs(t - k * step) < 1_000 for t, k in zip(times, [1] * 3 + [2] * 3 + [3] * 3,
                                                       strict=True))


def test_sim_time_before_the_first_clock_starts_at_zero_and_a_clock_going_back_is_flagged(
        ) -> None:
    clock = LogClock()
    assert clock.log_time(5_000, clock_present=True) == 0
    assert clock.log_time(7_000, clock_present=True) == 2_000
    clock.clock(1_000_000_000, 8_000)
    assert clock.log_time(8_000, clock_present=True) == 1_000_000_000
    clock.clock(300_000_000, 9_000)  # a restarted simulator
    assert clock.went_back
    assert 1_000_000_000 < clock.log_time(9_000, clock_present=True) < 1_000_100_000  # in order


def test_log_times_follow_the_receive_times_not_the_order_messages_are_processed() -> None:
    """The executor may hand over a clock value before older scans still queued (seen
    under load): those scans keep the sim time of the step they were received in, so a
    command that answered them stays after them and the pair rule pairs it right."""
    step, wall_step = 300_000_000, 2_000_000
    clock = LogClock()
    clock.clock(0, 0)
    assert clock.log_time(10, clock_present=True) == 10
    # step 1's clock arrives first, then a scan received before it, then one after it
    clock.clock(step, wall_step)
    late_scan = clock.log_time(wall_step - 100, clock_present=True)
    command = clock.log_time(wall_step + 500, clock_present=True)
    assert 0 < late_scan < step <= command < step + 1_000
    # three steps of clock processed at once, then the scans received between them
    for k in (2, 3, 4):
        clock.clock(k * step, k * wall_step)
    scans = [clock.log_time(k * wall_step + 50, clock_present=True) for k in (4, 2, 3)]
    assert [t // step for t in scans] == [4, 2, 3]
    # a message received after the last step, long after: stays below where the next
    # step would be, and later messages still come later
    waits = [clock.log_time(4 * wall_step + w, clock_present=True)
             for w in (10**6, 10**8, 10**10)]
    assert waits == sorted(waits) and 4 * step < waits[0] and waits[-1] < 5 * step
    clock.clock(5 * step, 4 * wall_step + 10**10 + 1)
    assert clock.log_time(4 * wall_step + 10**10 + 2, clock_present=True) > waits[-1]
