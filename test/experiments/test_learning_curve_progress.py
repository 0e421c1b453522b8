"""learning-curve's progress counts learning steps trained and measured (issue 24.2): a
task is hours at the default budget, so a line counted in whole tasks said nothing for
hours; with worker processes (--jobs 2) the counts come back through a queue."""

from __future__ import annotations

from fuzzy_avoid.experiments.learning_curve import VARIANTS, Task, measure, work

MEASURE = {"worlds": 1, "starts": 1, "eval_steps": 20, "noise": [0.0], "seed": 0,
           "guarded": False}


def test_work_is_the_learning_steps_between_measurements() -> None:
    assert work([0, 1000, 3000]) == [1, 1000, 2000]
    assert work([500]) == [500]


def test_progress_rises_with_every_measurement_to_the_total_with_one_or_two_jobs() -> None:
    steps = (0, 40, 120)
    tasks = [Task(VARIANTS[v], "supervised", steps, 0, MEASURE, 1) for v in ("paper", "shared")]
    total = len(tasks) * sum(work(steps))
    results = {}
    for jobs in (1, 2):
        seen: list[int] = []
        results[jobs] = measure(tasks, jobs, progress=seen.append)
        assert seen == sorted(seen) and seen[-1] == total
        assert len(seen) == len(tasks) * len(steps)
    assert results[1] == results[2]
