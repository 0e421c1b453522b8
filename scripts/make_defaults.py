"""Re-make the shipped data from a clean tree: the demonstration bags, the ``default`` rule
base and the two learned baselines (``make defaults``).

Every shipped learned file comes from the project's own pipeline, in this order, with
relative paths only (so the provenance the files record names no machine path):

1. ``bags/rooms_demo_a``, ``bags/rooms_demo_b``: sim_node in lockstep + teleop's scripted
   demonstrator over ROS 2 (DDS on loopback, a domain of their own), 4500 commands each;
2. ``fuzzy_avoid/data/baselines/supervised.json``: ``fuzzy-avoid train-sl`` on both bags
   (the supervised phase, §V-A);
3. ``fuzzy_avoid/data/default_rulebase.json``: ``fuzzy-avoid train-rl`` from that supervised
   rule base (the mixed method: supervised, then reinforcement learning with the shared
   recipe, the best rule base of its validations on the tune split kept);
4. ``fuzzy_avoid/data/baselines/reinforcement.json``: reinforcement learning alone, the same
   recipe from the paper's initial rule base.

It refuses a tree with uncommitted changes to the code (the files would name a commit
that did not make them; the shipped data it re-makes does not count) and sets
``SOURCE_DATE_EPOCH`` to the commit's time, so the provenance dates are the commit's.
Run twice, it writes the same rule bases byte for byte and bags with the
same training pairs; the bags' bytes differ (log times are reception times, and how often
the lockstep simulator re-publishes a waiting scan depends on timing).
Intermediate files (checkpoints, logs) go to ``build/defaults/``.
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
WORK = Path("build/defaults")
#: (bag, sim_node start pose name, demonstrator seed): the shipped demonstrations.
BAGS = (("bags/rooms_demo_a", "corridor", 1), ("bags/rooms_demo_b", "l3", 2))
STEPS_PER_BAG = 4500
SUPERVISED = "fuzzy_avoid/data/baselines/supervised.json"
DEFAULT = "fuzzy_avoid/data/default_rulebase.json"
REINFORCEMENT = "fuzzy_avoid/data/baselines/reinforcement.json"
RL_STEPS = 2_000_000
VALIDATE_EVERY = 250_000
#: Why the rule bases are trained this way (kept in their provenance).
WHY_DEFAULT = (
    "train-rl's shared recipe (docs/design.md, 'Making RL learn'): the paper's recipe in one "
    "arena did not improve its supervised start on held-out worlds; the shared recipe does "
    "(`fuzzy-avoid experiment learning-curve`); the best of its validations on the tune split "
    "is kept")


def git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, check=True, capture_output=True,
                          text=True).stdout.strip()


def run(argv: list[str]) -> None:
    """Run one pipeline command from the repository root, echoing it."""
    print("$ " + shlex.join(argv), flush=True)
    subprocess.run(argv, cwd=ROOT, check=True)


def spawn(argv: list[str], log: Path) -> subprocess.Popen[bytes]:
    """Start one pipeline command from the repository root, its output to ``log``."""
    print("$ " + shlex.join(argv) + f"  > {log.relative_to(ROOT)}", flush=True)
    with log.open("wb") as out:
        return subprocess.Popen(argv, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT)


def record(bag: str, start: str, seed: int) -> None:
    """One demonstration: sim_node (lockstep) and the demonstrator, recorded by teleop."""
    from fuzzy_avoid.demo.launcher import Launcher, sim_params, wait_for

    target = ROOT / bag
    if target.exists():
        shutil.rmtree(target)
    logs = ROOT / WORK / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    launch = Launcher(env=dict(os.environ), log_dir=logs)
    try:
        print(f"$ sim_node world:=rooms lockstep:=true start:={start} & teleop "
              f"source:=demonstrator world:=rooms seed:={seed} max_steps:={STEPS_PER_BAG} "
              f"record:={bag}", flush=True)
        sim = launch.start(f"sim_node-{seed}", "sim_node",
                           sim_params("rooms", start=start))
        teleop = launch.start(f"teleop-{seed}", "teleop", {
            "source": "demonstrator", "world": "rooms", "seed": seed,
            "max_steps": STEPS_PER_BAG, "record": bag})
        wait_for(f"record {bag}", lambda: not teleop.alive(), [sim], timeout=1800)
        if teleop.popen.returncode != 0:
            raise SystemExit(f"make_defaults: teleop exited {teleop.popen.returncode}; log "
                             f"{teleop.log}:\n{teleop.tail()}")
    finally:
        launch.stop_all()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--allow-dirty", action="store_true",
                        help="run on a tree with uncommitted changes (the files then name "
                        "a '-dirty' commit; for trying the tool, not for shipping)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the RL runs from their checkpoints in build/defaults/ "
                             "(after an interrupted run of the same commit)")
    parser.add_argument("--skip-bags", action="store_true",
                        help="keep the bags, re-make only the rule bases")
    args = parser.parse_args(argv)
    os.chdir(ROOT)
    from fuzzy_avoid.experiments.common import DATA_PATHS

    code_changes = git("status", "--porcelain", "--untracked-files=no", "--", ":/",
                       *(f":(top,exclude){p}" for p in DATA_PATHS))
    if code_changes and not args.allow_dirty:
        print("make_defaults: the code has uncommitted changes; commit or stash them first "
              "(the files record the commit that made them; changes to the shipped data "
              f"itself, {', '.join(DATA_PATHS)}, do not count):\n{code_changes}",
              file=sys.stderr)
        return 1
    os.environ["SOURCE_DATE_EPOCH"] = git("log", "-1", "--format=%ct")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    (ROOT / WORK).mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    fa = str(Path(sys.executable).with_name("fuzzy-avoid"))
    if not args.skip_bags:
        from domain_coordinator import domain_id

        with domain_id() as dom:
            os.environ["ROS_DOMAIN_ID"] = str(dom)
            for bag, start, seed in BAGS:
                record(bag, start, seed)
    bags = [bag for bag, _, _ in BAGS]
    ckpts = {name: WORK / f"{name}_rl.ckpt.json" for name in ("default", "reinforcement")}
    if not args.resume:
        for old in ckpts.values():
            (ROOT / old).unlink(missing_ok=True)  # a fresh run, never a resumed one
        run([fa, "train-sl", *bags, "-o", SUPERVISED, "--png", "none", "--json", "--quiet"])
    # The two RL runs are independent: one core each.
    runs = []
    for init, out, name in ((SUPERVISED, DEFAULT, "default"),
                            ("paper-initial", REINFORCEMENT, "reinforcement")):
        ckpt = str(ckpts[name])
        common = ["--steps", str(RL_STEPS), "--checkpoint-every", str(VALIDATE_EVERY),
                  "--png", "none", "--json", "--quiet"]
        if args.resume and (ROOT / ckpt).exists():
            argv = [fa, "train-rl", "--resume", ckpt, *common]
        else:
            argv = [fa, "train-rl", "--init", init, "--seed", "0", "--validate-every",
                    str(VALIDATE_EVERY), "--why", WHY_DEFAULT, "-o", out,
                    "--checkpoint", ckpt, *common]
        runs.append(spawn(argv, ROOT / WORK / f"{name}_rl.log"))
    failed = [proc.args for proc in runs if proc.wait() != 0]
    if failed:
        print(f"make_defaults: failed: {failed} (logs in {WORK})", file=sys.stderr)
        return 1
    print(f"make_defaults: done in {time.monotonic() - t0:.0f} s; review `git diff --stat` "
          "and commit", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
