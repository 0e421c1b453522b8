"""`fuzzy-avoid experiment learning-curve`: the rule base alone against RL steps, held out.

Not in the paper, but the question its method must answer: does reinforcement learning
make the rule base better, in worlds it never saw?  For each start (the shipped
``supervised`` rule base, and the paper's initial one, ``paper-initial``) and each
*variant* of the learner (:data:`VARIANTS`: the paper's method as printed, the shared
recipe, and the shared recipe with one of its changes undone), one run is trained and its
current rule base (the learner's last, not a kept best) is measured at each of ``--steps``
learning steps:

* **alone** -- unguarded, no goal, on the held-out ``tune`` split of generated worlds
  (:func:`fuzzy_avoid.experiments.validation.score_alone`): the collision-free rate and
  the mean speed;
* **guarded** (``--guarded``) -- the same runs inside the sonar filter and safety layer the
  avoidance node ships: collision-free rate and the share of decisions in which the guard
  changed the rule base's command (its interventions).

A learning step is one robot's step (a shared run of N robots makes N per batch step, so
its measured steps are the first multiple of N at or past each requested one).  Outputs:
``learning_curve.md``, ``learning_curve.json`` and ``learning_curve.png``.  Every run is
independent, so ``--jobs 2`` runs two at once with the same results.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from queue import Empty
from typing import Any

from fuzzy_avoid.core.reinforcement import RLParams
from fuzzy_avoid.core.rl_params import recipe_params
from fuzzy_avoid.core.rulebase import RuleBase
from fuzzy_avoid.core.safety import GUARD_ON
from fuzzy_avoid.errors import CliError
from fuzzy_avoid.experiments import skeleton as sk
from fuzzy_avoid.experiments.baselines import controller
from fuzzy_avoid.experiments.common import markdown_table
from fuzzy_avoid.experiments.validation import score_alone
from fuzzy_avoid.files.rulebase_json import load_rulebase
from fuzzy_avoid.training.in_process import Relocation, RLTraining
from fuzzy_avoid.training.shared import SharedSetup, SharedTraining
from sim_node.world import load_world
from sim_node.worldgen import split_seeds


@dataclass(frozen=True)
class Variant:
    """One way of learning: the paper's single robot, or the shared recipe with changes."""

    name: str
    what: str
    shared: bool = True
    params: Mapping[str, Any] = field(default_factory=dict)
    setup: Mapping[str, Any] = field(default_factory=dict)

    def rl_params(self) -> RLParams:
        return recipe_params("shared" if self.shared else "paper", **dict(self.params))


#: The variants measured, in table order.
VARIANTS: dict[str, Variant] = {v.name: v for v in (
    Variant("paper", "the paper's method as printed: one robot in rl_arena, eq. (17), "
            "eq. (9), contacts end a trial, trapped robots moved (docs/design.md readings)",
            shared=False),
    Variant("shared", "the shared recipe: many robots in many generated worlds, one rule "
            "base (docs/design.md, 'Making RL learn')"),
    Variant("shared-eq17", "the shared recipe with eq. (17)'s normalised centres",
            params={"centres": "eq17"}),
    Variant("shared-eq9", "the shared recipe with eq. (9)'s reward (no progress term)",
            params={"reward": "eq9"}),
    Variant("shared-contact", "the shared recipe where only a contact ends a trial",
            params={"failure": "contact"}),
    Variant("shared-perturbation", "the shared recipe with eq. (16)'s y' - y after the clip",
            params={"eligibility": "perturbation"}),
    Variant("shared-arena", "the shared recipe in rl_arena only (as many robots)",
            setup={"train_worlds": 0, "named_worlds": ("rl_arena",), "robots": 512}),
    Variant("shared-table-iv-spg", "the shared recipe with Table IV's SPG scales a_1, a_2",
            params={"a1": 0.03, "a2": math.pi / 50}),
)}
DEFAULT_VARIANTS = ("paper", "shared", "shared-eq17", "shared-eq9", "shared-contact",
                    "shared-perturbation", "shared-arena", "shared-table-iv-spg")
STARTS = ("supervised", "paper-initial")
DEFAULT_STEPS = (0, 1_000, 3_000, 10_000, 30_000, 100_000, 300_000, 1_000_000)
#: Budgets of `fuzzy-avoid report --budget tiny|small`.
REPORT_ARGS = {
    "tiny": ["--variants", "paper,shared", "--steps", "0,1000,3000", "--worlds", "3",
             "--starts", "4", "--setup-worlds", "4"],
    "small": ["--variants", "paper,shared", "--steps", "0,3000,30000", "--worlds", "10",
              "--starts", "10", "--setup-worlds", "8"],
}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sk.add_experiment(
        sub, "learning-curve", aliases=["learning_curve"], run=_run,
        help="the rule base alone on held-out worlds against RL steps, per start and variant",
        description="Train each learner variant from each start and measure its current "
        "rule base, unguarded (and guarded with --guarded), on the held-out tune split at "
        "the given learning steps; writes DIR/learning_curve.{md,json,png}.",
    )
    p.add_argument("--variants", default=",".join(DEFAULT_VARIANTS), metavar="A,B,...",
                   help="learner variants (default: all; known: "
                   + ", ".join(VARIANTS) + ")")
    p.add_argument("--from", dest="starts_from", default=",".join(STARTS), metavar="A,B",
                   help="start rule bases (default supervised,paper-initial; a file works)")
    p.add_argument("--steps", default=",".join(str(s) for s in DEFAULT_STEPS),
                   metavar="S,S,...", help="learning steps at which to measure "
                   "(default 0,1000,...,1000000)")
    p.add_argument("--worlds", type=int, default=20, help="tune-split worlds (default 20)")
    p.add_argument("--starts", type=int, default=10, help="random starts per world (10)")
    p.add_argument("--eval-steps", type=int, default=300, help="steps per run (300 = 90 s)")
    sk.add_noise(p, (0.0,), "sonar noise of the measurement runs (default 0)", "N,N")
    p.add_argument("--setup-worlds", type=int, default=None, metavar="W",
                   help="training worlds of the shared variants (default: the recipe's)")
    p.add_argument("--guarded", action="store_true",
                   help="also measure inside the guard (sonar filter + safety layer)")
    sk.add_seed(p, "seed of training and measuring")
    p.add_argument("--jobs", type=int, default=1, help="runs trained at once (default 1)")
    sk.add_quiet(p)


def _ints(text: str, what: str) -> list[int]:
    try:
        values = sorted({int(float(s)) for s in text.split(",") if s.strip()})
    except ValueError:
        raise CliError(f"{what}: not a list of numbers: {text!r}", 2) from None
    if not values or values[0] < 0:
        raise CliError(f"{what}: give numbers >= 0, e.g. 0,1000,10000", 2)
    return values


def start_rulebase(name: str) -> RuleBase:
    """A start by name: a learned baseline, ``paper-initial``/``default``, or a file."""
    if name == "supervised":
        rb = getattr(controller(name), "rule_base", None)
        assert rb is not None
        return rb
    return load_rulebase(name)


@dataclass(frozen=True)
class Task:
    """One training run and its measurements (picklable, for --jobs)."""

    variant: Variant
    start: str
    steps: tuple[int, ...]
    seed: int
    measure: Mapping[str, Any]
    setup_worlds: int | None = None


class _Trainer:
    """The two training loops behind one interface: ``steps``, ``advance(until)``."""

    def __init__(self, task: Task, init: RuleBase) -> None:
        v = task.variant
        self.shared = v.shared
        if v.shared:
            overrides = dict(v.setup)
            if task.setup_worlds is not None and "train_worlds" not in overrides:
                overrides["train_worlds"] = task.setup_worlds
            self.run: Any = SharedTraining.create(init, SharedSetup(**overrides),
                                                  v.rl_params(), seed=task.seed)
        else:
            world = load_world("rl_arena")
            self.run = RLTraining.create(init, world, params=v.rl_params(), seed=task.seed,
                                         starts=[tuple(world.default_start)],
                                         relocation=Relocation())

    @property
    def steps(self) -> int:
        return int(self.run.steps)

    def advance(self, until: int) -> None:
        if self.shared:
            self.run.run(until)
        elif until > self.steps:
            self.run.run(until - self.steps)

    def counts(self) -> dict[str, int]:
        if self.shared:
            s = self.run.summary()
            return {"contacts": s["collisions"], "eq9_failures": s["eq9_failures"]}
        return {"contacts": int(self.run.collisions()[0]),
                "eq9_failures": int(self.run.failures()[0])}

    def rulebase(self) -> RuleBase:
        return self.run.rulebase() if self.shared else self.run.learner.rulebase(0)


def measure_rulebase(rb: RuleBase, m: Mapping[str, Any]) -> dict[str, Any]:
    """The figures of one rule base (alone, and guarded when asked)."""
    seeds = split_seeds("tune", int(m["worlds"]))

    def score(guard: Any = None) -> dict[str, float]:
        extra = {} if guard is None else {"guard": guard}
        return score_alone(rb, seeds, starts=int(m["starts"]), steps=int(m["eval_steps"]),
                           noise=tuple(m["noise"]), seed=int(m["seed"]), **extra)

    row: dict[str, Any] = {"alone": score()}
    if m.get("guarded"):
        row["guarded"] = score(GUARD_ON)
    return row


def work(steps: Sequence[int]) -> list[int]:
    """The progress units of reaching and measuring each of ``steps``: the learning steps
    trained since the one before (at least 1, for a measurement with no training)."""
    return [max(1, b - a) for a, b in zip([0, *steps[:-1]], steps, strict=True)]


def run_task(task: Task, done: Any = None) -> dict[str, Any]:
    """Train one run and measure it at each requested step; ``done``: a queue that gets
    the :func:`work` units of each measurement when it is made."""
    trainer = _Trainer(task, start_rulebase(task.start))
    rows = []
    for target, units in zip(task.steps, work(task.steps), strict=True):
        trainer.advance(target)
        rows.append({"step": trainer.steps, **trainer.counts(),
                     **measure_rulebase(trainer.rulebase(), task.measure)})
        if done is not None:
            done.put(units)
    return {"variant": task.variant.name, "start": task.start, "rows": rows}


def measure(tasks: Sequence[Task], jobs: int = 1,
            progress: Callable[[int], None] | None = None) -> list[dict[str, Any]]:
    """Every task's rows, in task order (``jobs`` > 1: in worker processes).

    ``progress(k)``: k :func:`work` units done, learning steps trained and measured over
    all tasks, not whole tasks: a task is hours at the default budget, and a rate counted
    in tasks would say nothing for hours, then jump."""
    count = [0]

    class _Done:
        @staticmethod
        def put(units: int) -> None:
            count[0] += units
            if progress is not None:
                progress(count[0])

    if jobs <= 1 or len(tasks) <= 1:
        return [run_task(t, _Done) for t in tasks]
    with multiprocessing.Manager() as manager, ProcessPoolExecutor(max_workers=jobs) as pool:
        queue = manager.Queue()
        futures = [pool.submit(run_task, t, queue) for t in tasks]
        while not all(f.done() for f in futures):
            try:
                _Done.put(queue.get(timeout=0.5))
            except Empty:
                continue
        while not queue.empty():
            _Done.put(queue.get())
        return [f.result() for f in futures]


def target_checks(results: Sequence[Mapping[str, Any]]) -> list[str]:
    """The issue's learning-curve targets for the ``shared`` variant, met or missed."""
    lines = []
    for res in results:
        if res["variant"] != "shared":
            continue
        rows = res["rows"]
        start = rows[0]["alone"]["collision_free"]
        later = [r for r in rows if r["step"] > 10_000]
        worst = min((r["alone"]["collision_free"] for r in later), default=None)
        if worst is not None:
            ok = worst >= start - 0.02
            lines.append(f"`shared` from `{res['start']}`: never more than 2 points below "
                         f"its start ({start:.3f}) after 10 k steps — "
                         f"{'met' if ok else 'missed'} (lowest {worst:.3f})")
        final = rows[-1]["alone"]["collision_free"]
        lines.append(f"`shared` from `{res['start']}`: {start:.3f} at step 0 → {final:.3f} "
                     f"at step {rows[-1]['step']}")
    return lines


def markdown(results: Sequence[Mapping[str, Any]], params: Mapping[str, Any]) -> str:
    out = ["# Learning curve — the rule base alone on held-out worlds against RL steps", ""]
    out.append(
        f"Each variant trained from each start; at each measured learning step its current "
        f"rule base drives alone (unguarded, no goal) from {params['starts']} random starts "
        f"in each of {params['worlds']} generated worlds of the `tune` split, "
        f"{params['eval_steps']} steps per run, sonar noise {params['noise']}. "
        "Contacts and eq. (9) failures are those of the training run so far.")
    guarded = bool(params.get("guarded"))
    for start in dict.fromkeys(r["start"] for r in results):
        out += ["", f"## From `{start}`", ""]
        headers = ["variant", "step", "collision-free", "mean speed (m/s)",
                   "training contacts", "training eq. 9 failures"]
        if guarded:
            headers += ["guarded: collision-free", "guarded: interventions"]
        body = []
        for res in results:
            if res["start"] != start:
                continue
            for r in res["rows"]:
                row = [f"`{res['variant']}`", r["step"],
                       f"{r['alone']['collision_free']:.3f}",
                       f"{r['alone']['mean_speed']:.3f}", r["contacts"], r["eq9_failures"]]
                if guarded:
                    g = r["guarded"]
                    row += [f"{g['collision_free']:.3f}", f"{g['interventions']:.4f}"]
                body.append(row)
        out.append(markdown_table(headers, body))
    checks = target_checks(results)
    if checks:
        out += ["", "**Targets:**", "", *(f"- {c}" for c in checks)]
    out += ["", "Variants: " + "; ".join(f"`{VARIANTS[n].name}` — {VARIANTS[n].what}"
                                        for n in dict.fromkeys(r["variant"] for r in results))
            + ".", "", "Picture: `learning_curve.png`."]
    return "\n".join(out) + "\n"


def _run(args: argparse.Namespace) -> int:
    names = [s.strip() for s in args.variants.split(",") if s.strip()]
    unknown = [n for n in names if n not in VARIANTS]
    if unknown or not names:
        raise CliError(f"--variants: unknown {', '.join(unknown) or '(none)'} "
                       f"(known: {', '.join(VARIANTS)})", 2)
    starts = [s.strip() for s in args.starts_from.split(",") if s.strip()]
    for s in starts:
        start_rulebase(s)  # a missing or bad start fails here, before any training
    steps = tuple(_ints(args.steps, "--steps"))
    noise = sk.parse_noise(args.noise, "0,0.3")
    if args.worlds < 1 or args.starts < 1 or args.eval_steps < 1 or args.jobs < 1:
        raise CliError("--worlds, --starts, --eval-steps and --jobs must be >= 1", 2)
    m = {"worlds": args.worlds, "starts": args.starts, "eval_steps": args.eval_steps,
         "noise": noise, "seed": args.seed, "guarded": bool(args.guarded)}
    tasks = [Task(VARIANTS[v], s, steps, args.seed, m, args.setup_worlds)
             for s in starts for v in names]
    total = len(tasks) * sum(work(steps))
    bar = sk.progress(total, "learning-curve", args.quiet)
    results = measure(tasks, args.jobs, progress=lambda k: bar.update(k, force=True))
    bar.close(total)
    out = sk.output_dir(args)
    from fuzzy_avoid.plots.rl import plot_learning_curve

    pic = plot_learning_curve(results, out / "learning_curve.png",
                              main=("paper", "shared"))
    params = {"variants": names, "starts_from": starts, "steps": list(steps), **m,
              "setup_worlds": args.setup_worlds, "jobs": args.jobs}
    data = {"results": results, "pictures": [pic.name],
            "variants": {n: {"what": VARIANTS[n].what,
                             "rl_parameters": VARIANTS[n].rl_params().to_dict(),
                             "setup": dict(VARIANTS[n].setup)} for n in names}}
    sk.finish(out, "learning_curve", data, markdown(results, params), params)
    return 0


__all__ = ["DEFAULT_STEPS", "VARIANTS", "Variant", "measure", "register", "run_task"]
