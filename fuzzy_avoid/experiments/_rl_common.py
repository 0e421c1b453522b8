"""Shared parts of the reinforcement-learning experiments (table5, compare, rl-variants).

* their start (:func:`setup`, options by :func:`add_learning_options`): the sizes checked,
  the output directory, the log, and the initial rule base -- ``supervised`` (the default)
  trains one on the shipped demonstration bags with the supervised phase (once per
  process, a copy in the output directory), anything else goes to
  :func:`fuzzy_avoid.files.rulebase_json.load_rulebase`;
* batch learning runs on the library simulator with a progress line, and the greedy
  replay of what they learned (:func:`learn_and_replay`);
* the measures of §V-B: collisions over learning, steps until a long collision-free
  stretch, trapped runs (the one definition, :func:`trapped`), and a zigzag measure of the
  learned behaviour.
"""

from __future__ import annotations

import argparse
import hashlib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import fuzzy_avoid.bag.pairs as bag_pairs
import fuzzy_avoid.core.adaptation as adaptation
import fuzzy_avoid.core.inference as inference
import fuzzy_avoid.core.pairing as pairing
import fuzzy_avoid.core.rulebase as rulebase
import fuzzy_avoid.core.sensing as sensing
import fuzzy_avoid.core.supervised as supervised
from fuzzy_avoid.core.reinforcement import RLParams, recommended_action
from fuzzy_avoid.core.rulebase import RuleBase, firing_strengths, paper_initial
from fuzzy_avoid.core.sensing import group_distances
from fuzzy_avoid.errors import BaselineMissingError, CliError
from fuzzy_avoid.experiments import shipped
from fuzzy_avoid.experiments import skeleton as sk
from fuzzy_avoid.experiments.evaluation import run_navigation
from fuzzy_avoid.files.rulebase_json import load_rulebase, save_rulebase
from fuzzy_avoid.progress import Progress
from fuzzy_avoid.training.in_process import Relocation, RLTraining, revisit_fraction
from fuzzy_avoid.training.online import supervised_from_bags

FloatArray = NDArray[np.float64]

#: Collision-free stretch that counts as "learned" (§V-B.2: no collision for 2000 steps).
QUIET_STEPS = 2000
#: What "trapped" means: the loop test of the relocation rule of training (its revisit
#: fraction, radius, gap and extent; the window is the caller's).
TRAP = Relocation()
#: Steering changes above this (rad) with alternating sign count as a zigzag.
ZIGZAG_MIN = math.radians(2.0)


# -- initial rule base --------------------------------------------------------------------


#: Supervised starts computed in this process (KEY -> rule base): a report runs several
#: experiments in one process and trains the start once.  Nothing is kept on disk but the
#: copy in each experiment's output directory: everything a run writes goes there.
_SUPERVISED: dict[str, RuleBase] = {}


def _supervised_key(bags: Sequence[Path]) -> str:
    """Hash of what the supervised start depends on: the bags and the code that reads and
    learns them (pairs, group distances, the descent, Table I's controller, inference)."""

    h = hashlib.sha256()
    for bag in bags:
        h.update(bag.name.encode())
        for f in sorted(bag.iterdir()) if bag.is_dir() else [bag]:
            if f.is_file():
                st = f.stat()
                h.update(f"{f.name}:{st.st_size}".encode())
        if (bag / "metadata.yaml").is_file():
            h.update((bag / "metadata.yaml").read_bytes())
    for module in (supervised, adaptation, bag_pairs, pairing, sensing, rulebase, inference):
        h.update(Path(str(module.__file__)).read_bytes())
    return h.hexdigest()[:16]


def resolve_init(spec: str, out_dir: Path, log: Any = None) -> tuple[RuleBase, str]:
    """The initial rule base named by ``spec`` and a description of where it came from.

    ``supervised``: the supervised phase on the shipped bags, trained once per process
    (KEY, a hash of the bags and of the supervised-learning code, names it); a copy goes to
    ``out_dir/supervised_init.json`` so the results directory says what was used.  Nothing
    is written outside ``out_dir``.
    """

    if spec != "supervised":
        return load_rulebase(spec), spec
    bags = shipped.shipped_bags()
    if not bags:
        raise BaselineMissingError("no shipped demonstration bags found for --init supervised "
                                "(give --init FILE instead)")
    names = [b.name for b in bags]
    key = _supervised_key(bags)
    rb = _SUPERVISED.get(key)
    if rb is None:
        if log is not None:
            log(f"supervised phase on {len(bags)} shipped bag(s)")
        rb, summary = supervised_from_bags([str(b) for b in bags], paper_initial())
        rb = rb.replace(provenance={**rb.provenance, "made_by": "fuzzy_avoid experiments "
                                    "(supervised start)", "supervised": summary,
                                    "supervised_bag_names": names, "cache_key": key})
        _SUPERVISED[key] = rb
    out_dir.mkdir(parents=True, exist_ok=True)
    save_rulebase(rb, out_dir / "supervised_init.json")
    return rb, f"supervised on the shipped bags ({', '.join(names)}; `supervised_init.json`)"


# -- the skeleton of the learning experiments ----------------------------------------------


@dataclass(frozen=True)
class Setup:
    """What every learning experiment starts from: its output directory, its log and the
    initial rule base (with where it came from)."""

    out: Path
    log: Callable[[str], None]
    init: RuleBase
    init_desc: str


def add_learning_options(p: argparse.ArgumentParser, *, init_help: str,
                         tau_help: str | None = None, replay_steps: int | None = None
                         ) -> None:
    """``--init``, ``--tau``, ``--replay-steps`` (when ``replay_steps``, its default),
    ``--seed`` and ``--quiet``: the options compare and rl-variants share."""
    p.add_argument("--init", default="supervised", help=init_help)
    p.add_argument("--tau", type=float, default=0.25, help=tau_help)
    if replay_steps is not None:
        p.add_argument("--replay-steps", type=int, default=replay_steps,
                       help=f"greedy replay length (default {replay_steps})")
    sk.add_seed(p)
    sk.add_quiet(p, None)


def setup(args: argparse.Namespace, experiment: str) -> Setup:
    """Check ``--runs``, ``--steps`` (and ``--replay-steps``), make ``-o DIR`` and resolve
    ``--init`` (:func:`resolve_init`)."""
    replay = getattr(args, "replay_steps", None)
    if args.runs < 1 or args.steps < 1 or (replay is not None and replay < 2):
        raise CliError("--runs and --steps must be >= 1"
                       + ("" if replay is None else ", --replay-steps >= 2"), 2)
    out = sk.output_dir(args)
    log = sk.logger(experiment, args.quiet)
    init, init_desc = resolve_init(args.init, out, log)
    return Setup(out, log, init, init_desc)


def learn_and_replay(init: RuleBase, world: Any, params: RLParams, args: argparse.Namespace,
                     *, starts: FloatArray, replay_starts: FloatArray, label: str
                     ) -> tuple[RLTraining, dict[str, Any]]:
    """``--runs`` learning runs of ``--steps`` steps from ``starts``, then each learned rule
    base replayed greedily for ``--replay-steps`` steps from ``replay_starts``."""
    tr = run_batch(init, world, n=args.runs, steps=args.steps, params=params,
                   seed=args.seed, starts=starts, label=label, quiet=args.quiet)
    replay = greedy_replay(world, tr.learner.x, tr.learner.centres(), replay_starts,
                           args.replay_steps, params.time_step)
    return tr, replay


# -- runs ------------------------------------------------------------------------------------


def run_batch(init: RuleBase, world: Any, *, n: int, steps: int, params: RLParams,
              seed: int, taus: Sequence[float] | None = None,
              starts: FloatArray | None = None, label: str = "runs",
              quiet: bool = False) -> RLTraining:
    """``n`` learning runs of ``steps`` steps in one batch, with a progress line."""

    tr = RLTraining.create(init, world, n=n, params=params, seed=seed, taus=taus,
                           starts=starts)
    progress = Progress(steps, label, enabled=not quiet)

    def on_step(t: RLTraining) -> None:
        if t.steps % 100 == 0:
            progress.update(t.steps, collisions=int(t.collisions().sum()))

    tr.run(steps, on_step=on_step)
    progress.close(tr.steps, collisions=int(tr.collisions().sum()))
    return tr


def start_poses(world: Any, n: int, seed: int) -> FloatArray:
    """``n`` start poses: the world's named starts first, then random free poses."""
    named = np.array([tuple(p) for p in world.starts.values()], dtype=float).reshape(-1, 3)
    if len(named) >= n:
        return named[:n].copy()
    rng = np.random.default_rng(seed)
    extra = world.sample_free_poses(n - len(named), rng, clearance=0.45)
    return np.vstack([named, extra])


# -- measures -------------------------------------------------------------------------------


def quiet_start(collided: NDArray[np.bool_], quiet: int = QUIET_STEPS) -> list[int | None]:
    """Per run: the first step after which ``quiet`` steps passed without a collision.

    ``collided`` (T, N).  0 if the run never collided in its first ``quiet`` steps; None
    if no such stretch fits in the run.
    """
    total, n = collided.shape
    out: list[int | None] = []
    for i in range(n):
        hits = np.flatnonzero(collided[:, i])
        starts = np.concatenate([[0], hits + 1])
        ends = np.concatenate([hits, [total]])
        ok = np.flatnonzero(ends - starts >= quiet)
        out.append(int(starts[ok[0]]) if len(ok) else None)
    return out


def trapped(poses: FloatArray, world: Any, window: int = QUIET_STEPS) -> list[bool]:
    """Per run: is the robot circulating in a small loop at the end?

    ``poses`` (T, N, 3).  Trapped = in the final ``window`` steps at least ``TRAP.revisit``
    of the positions come back within ``TRAP.radius`` of one at least ``TRAP.gap`` steps
    older, and the region the window covers spans at most ``TRAP.extent`` of the world's
    diagonal (a loop around one or two obstacles, or a back-and-forth between two, as in
    Figs. 9(d) and 10) -- not a tour of the whole world.
    """
    xmin, ymin, xmax, ymax = world.bounds
    diag = math.hypot(xmax - xmin, ymax - ymin)
    out = []
    for i in range(poses.shape[1]):
        xy = poses[-window:, i, :2]
        extent = float(np.hypot(*(xy.max(axis=0) - xy.min(axis=0))))
        out.append(bool(revisit_fraction(xy, TRAP.radius, TRAP.gap) >= TRAP.revisit
                        and extent <= TRAP.extent * diag))
    return out


def trapped_text(window: int = QUIET_STEPS) -> str:
    """The definition of :func:`trapped` in words, for the reports."""
    return (f"in the final {window} steps ≥ {100 * TRAP.revisit:.0f} % of the positions "
            f"revisit an earlier one within {TRAP.radius:g} m, in a region spanning "
            f"≤ {'half' if TRAP.extent == 0.5 else f'{TRAP.extent:g} of'} the world's "
            "diagonal")


def zigzag(steer: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Per run: (mean |Δy2| in degrees, rate of sign-alternating turns) of ``steer`` (T, N).

    A step counts as a zigzag when the steering change flips sign relative to the
    previous change and both are larger than ZIGZAG_MIN: left-right-left wiggling.
    """
    dy = np.diff(steer, axis=0)
    mean_abs = np.degrees(np.abs(dy).mean(axis=0))
    big = np.abs(dy) > ZIGZAG_MIN
    flips = (np.sign(dy[1:]) != np.sign(dy[:-1])) & big[1:] & big[:-1]
    return mean_abs, flips.mean(axis=0)


class LearnedRuleBases:
    """N learned rule bases as one controller: robot i steers with centres ``centres[i]``
    (N, 2, 243) on the shared frozen breakpoints ``x`` (eq. 3, no perturbation)."""

    name = "learned"

    def __init__(self, x: FloatArray, centres: FloatArray) -> None:
        self.x = x
        self.centres = centres

    def act(self, ranges: FloatArray) -> tuple[FloatArray, FloatArray]:
        d, _ = group_distances(ranges)
        y = recommended_action(firing_strengths(self.x, d), self.centres)
        return y[:, 0], y[:, 1]


def greedy_replay(world: Any, x: FloatArray, centres: FloatArray, starts: FloatArray,
                  steps: int, time_step: float = 0.3) -> dict[str, Any]:
    """Drive N robots with N learned rule bases, no perturbation, no learning, no goal.

    ``centres`` (N, 2, 243) with the shared frozen breakpoints ``x``.  Collisions are
    backtracked as in training.  Returns poses (T, N, 3), contacts (N,), and the
    commands the rule bases gave: steer (T, N), speed (T, N).
    """
    runs = run_navigation(world, LearnedRuleBases(x, centres), starts=starts, goal=None,
                          max_steps=steps, record=True, time_step=time_step,
                          collisions="backtrack")
    asked = np.stack(runs.requested, axis=1)  # (T, N, 2)
    return {"poses": np.stack([t[1:] for t in runs.trajectories], axis=1),
            "contacts": runs.contacts, "steer": asked[:, :, 1], "speed": asked[:, :, 0]}


def spearman(x: Sequence[float] | FloatArray, y: Sequence[float] | FloatArray) -> float:
    """Spearman's rank correlation of two series (ties get their mean rank); NaN if a series
    is constant."""
    def ranks(values: Sequence[float] | FloatArray) -> FloatArray:
        a = np.asarray(values, dtype=float)
        order = np.argsort(a, kind="stable")
        r = np.empty(len(a))
        r[order] = np.arange(len(a), dtype=float)
        for v in np.unique(a):
            tie = a == v
            r[tie] = r[tie].mean()
        return r

    rx, ry = ranks(x), ranks(y)
    if rx.std() == 0 or ry.std() == 0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


def mean_sd(values: Sequence[float] | FloatArray) -> tuple[float, float]:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return math.nan, math.nan
    return float(arr.mean()), float(arr.std(ddof=1)) if arr.size > 1 else 0.0


def fmt_ms(mean: float, sd: float, digits: int = 3) -> str:
    """``mean ± sd`` with ``digits`` significant digits."""
    if math.isnan(mean):
        return "n/a"
    return f"{mean:.{digits}g} ± {sd:.{digits}g}"
