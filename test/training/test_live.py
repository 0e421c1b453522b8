"""Live demonstrations without ROS: the stream pairer gives the bags' pairs, the live learner
learns what train_online learns from them, and a live phase saves, resumes and hands over
to reinforcement learning."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fuzzy_avoid.core.constants import SONAR_COUNT, TIME_STEP
from fuzzy_avoid.core.pairing import Commands, SonarReadings, pair_commands
from fuzzy_avoid.core.rulebase import paper_initial
from fuzzy_avoid.core.supervised import train_online
from fuzzy_avoid.errors import InputError
from fuzzy_avoid.training.live import LivePairer, LiveSupervised
from fuzzy_avoid.training.online import OnlineTrainer, rebased

STEP = round(TIME_STEP * 1e9)


Readings = list[tuple[int, int, float]]
CommandList = list[tuple[int, float, float]]


def _drive(n: int, seed: int) -> tuple[Readings, CommandList]:
    """A recording as a robot makes it: per step 24 readings (a few ms apart, some missing,
    a NaN now and then), a command 5-40 ms later (some zero, some after a gap)."""
    rng = np.random.default_rng(seed)
    readings, commands = [], []
    t = 10**12
    for step in range(n):
        for k in range(SONAR_COUNT):
            if rng.random() < 0.02:
                continue  # a lost reading
            value = float(rng.uniform(0.12, 2.2)) if rng.random() > 0.01 else float("nan")
            readings.append((k, t + int(rng.integers(0, 3_000_000)), value))
        t_cmd = t + int(rng.integers(5_000_000, 40_000_000))
        z = 0.0 if step % 37 == 0 else float(rng.uniform(-2.0, 2.0))
        commands.append((t_cmd, 0.0 if z == 0.0 else 0.15, z))
        t += STEP if step % 50 else 3 * STEP  # now and then a pause: stale sonars
    return readings, commands


def _bag_rule(readings: list[tuple[int, int, float]],
              commands: list[tuple[int, float, float]]) -> tuple[np.ndarray, np.ndarray]:
    """What read_pairs would make of a bag with these messages (the pair rule at once)."""
    sonars = {}
    for k in range(SONAR_COUNT):
        mine = [(t, v) for kk, t, v in readings if kk == k]
        sonars[k + 1] = SonarReadings(np.array([t for t, _ in mine], dtype=np.int64),
                                      np.array([v for _, v in mine]),
                                      np.ones(len(mine), dtype=bool))
    cmds = Commands(np.array([c[0] for c in commands], dtype=np.int64),
                    np.array([c[2] for c in commands]),
                    np.array([c[1] == 0.0 and c[2] == 0.0 for c in commands]))
    pairs = pair_commands(sonars, cmds, TIME_STEP)
    return pairs.d, pairs.y2d


def _stream(pairer: LivePairer, readings: list[tuple[int, int, float]],
            commands: list[tuple[int, float, float]], seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Feed the messages as an executor hands them over: in arrival order, but shuffled
    within 50 ms; pair after every message (the node pairs every 100 ms), flush at the end."""
    rng = np.random.default_rng(seed)
    events = [(t, 0, (k, t, v)) for k, t, v in readings] + [(c[0], 1, c) for c in commands]
    events.sort(key=lambda e: e[0] + int(rng.integers(0, 50_000_000)))
    ds, ys = [], []
    for t, kind, item in events:
        if kind == 0:
            pairer.reading(item[0], item[1], item[2])
        else:
            pairer.command(item[0], item[1], item[2])
        p = pairer.due(t)
        ds.append(p.d)
        ys.append(p.y2d)
    p = pairer.flush()
    ds.append(p.d)
    ys.append(p.y2d)
    return np.concatenate(ds), np.concatenate(ys)


def test_the_stream_pairer_makes_the_bags_pairs_in_their_order() -> None:
    readings, commands = _drive(400, seed=1)
    want_d, want_y = _bag_rule(readings, commands)
    pairer = LivePairer(TIME_STEP, settle=0.1)
    got_d, got_y = _stream(pairer, readings, commands, seed=2)
    assert len(want_y) > 300 and pairer.skipped["stale_sonar"] > 0  # the rule had work
    assert pairer.skipped["stopped"] > 0
    np.testing.assert_array_equal(got_d, want_d)
    np.testing.assert_array_equal(got_y, want_y)
    assert pairer.pairs == len(want_y) and pairer.commands == len(commands)
    assert pairer.waiting == 0
    # without the settle time, a command handed over before its scan's readings pairs
    # with the scan before: the settle time is what makes the pairs the bags'
    hasty_d, _ = _stream(LivePairer(TIME_STEP, settle=0.0), readings, commands, seed=2)
    assert len(hasty_d) != len(want_d) or not np.array_equal(hasty_d, want_d)


def test_the_pairer_forgets_old_readings() -> None:
    pairer = LivePairer(TIME_STEP)
    for step in range(2000):
        for k in range(SONAR_COUNT):
            pairer.reading(k, step * STEP, 1.0)
        pairer.due(step * STEP)
    kept = max(len(h) for h in pairer._readings)
    assert kept < 20  # about (1.5 dT + 2 s) of readings, not 2000


def test_a_command_nobody_can_pair_is_counted_not_raised() -> None:
    pairer = LivePairer(TIME_STEP)
    pairer.command(5 * STEP, 0.1, 0.2)  # no reading at all
    pairer.undecodable()
    assert len(pairer.flush().y2d) == 0
    assert pairer.skipped["stale_sonar"] == 1 and pairer.skipped["undecodable"] == 1
    assert pairer.commands == 2
    with pytest.raises(InputError):
        LivePairer(0.0)


def test_the_live_learner_learns_what_train_online_learns() -> None:
    readings, commands = _drive(300, seed=3)
    d, y = _bag_rule(readings, commands)
    init = paper_initial()
    want = train_online(init, d, y).rulebase
    live = LiveSupervised(init)
    live.train(d[:100], y[:100])
    live.train(d[100:], y[100:])
    got = live.rulebase()
    np.testing.assert_array_equal(got.breakpoints, want.breakpoints)
    np.testing.assert_array_equal(got.steer, want.steer)
    np.testing.assert_array_equal(got.speed, init.speed)
    assert live.trained == len(y)


def _trainer(tmp_path: Path, name: str = "rb") -> OnlineTrainer:
    return OnlineTrainer.start(paper_initial(), output=tmp_path / f"{name}.json",
                               checkpoint=tmp_path / f"{name}.ckpt.json", seed=2)


def test_a_live_phase_saves_resumes_and_hands_over(tmp_path: Path) -> None:
    readings, commands = _drive(200, seed=4)
    trainer = _trainer(tmp_path)
    for _ in range(30):  # some reinforcement first
        trainer.decide([1.0] * 24, False)
    trainer.start_live()
    assert trainer.phase == "live"
    with pytest.raises(InputError, match="live demonstrations"):
        trainer.decide([1.0] * 24, False)
    before = trainer.current()
    for k, t, v in readings[: len(readings) // 2]:
        trainer.reading(k, t, v)
    for c in commands[: len(commands) // 2]:
        trainer.command(*c)
    first = trainer.learn_due(commands[len(commands) // 2][0])
    assert first > 50
    trainer.save("live demonstrations (in progress)")

    again = OnlineTrainer.resume(tmp_path / "rb.ckpt.json", output=tmp_path / "rb.json")
    assert again.phase == "live" and again.pairs == first and again.steps == 30
    np.testing.assert_allclose(again.current().steer, trainer.current().steer, atol=1e-12)
    np.testing.assert_allclose(again.current().breakpoints, trainer.current().breakpoints,
                               atol=1e-12)
    assert not np.allclose(again.current().steer, before.steer)  # it learned
    np.testing.assert_array_equal(again.current().speed, before.speed)  # not the speeds
    assert again.stats.hits.sum() == trainer.stats.hits.sum() > 0

    # hand over to reinforcement: the learner is rebased on what the demonstrations made
    live_rb = again.current()
    rng_state = again.learner.rng.bit_generator.state
    again.start_rl()
    assert again.phase == "rl" and again.steps == 30
    rb = again.current()
    np.testing.assert_array_equal(rb.breakpoints, live_rb.breakpoints)
    np.testing.assert_allclose(rb.steer, live_rb.steer, atol=1e-15)
    assert again.learner.rng.bit_generator.state == rng_state  # the stream goes on
    again.decide([1.0] * 24, False)
    assert again.steps == 31
    # and back: the demonstrations start from the reinforcement learner's rule base
    again.start_live()
    np.testing.assert_allclose(again.current().steer, again.learner.rulebase(0).steer,
                               atol=1e-15)
    assert again.pairs == first  # the counts go on over phases


def test_rebasing_keeps_the_critic_and_resets_the_actor(tmp_path: Path) -> None:
    trainer = _trainer(tmp_path)
    for i in range(50):
        trainer.decide([0.2 + 0.02 * (i % 7)] * 24, i % 13 == 0)
    learner = trainer.learner
    rb = learner.rulebase(0)
    new = rebased(learner, rb.replace(steer=np.clip(np.array(rb.steer) + 0.05, -1.0, 1.0)))
    np.testing.assert_array_equal(new.state.v, learner.state.v)
    assert not new.state.w.any() and not new.state.e.any()
    assert new.t == learner.t and int(new.state.collisions[0]) == int(learner.state.collisions[0])
    np.testing.assert_allclose(new.rulebase(0).steer,
                               np.clip(np.array(rb.steer) + 0.05, -1.0, 1.0), atol=1e-15)


def test_a_failed_save_in_a_live_phase_loses_nothing(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    from fuzzy_avoid.training import online

    readings, commands = _drive(120, seed=5)
    trainer = _trainer(tmp_path)
    trainer.start_live()
    for k, t, v in readings:
        trainer.reading(k, t, v)
    for c in commands:
        trainer.command(*c)
    learned = trainer.flush_live()
    real = online.save_rulebase

    def full(*_a: object, **_k: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(online, "save_rulebase", full)
    saved = trainer.try_save("live demonstrations (in progress)")
    assert saved.output_error == "No space left on device" and saved.checkpoint_error is None
    assert trainer.phase == "live" and trainer.pairs == learned > 50  # still all there
    monkeypatch.setattr(online, "save_rulebase", real)
    assert trainer.try_save("live demonstrations (in progress)").ok
    again = OnlineTrainer.resume(tmp_path / "rb.ckpt.json", output=tmp_path / "rb.json")
    assert again.pairs == learned
    np.testing.assert_allclose(again.current().steer, trainer.current().steer, atol=1e-12)
