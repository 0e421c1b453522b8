"""`fuzzy-avoid world list|show|check|plot`: the simulator's worlds (format: docs/worlds.md)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from fuzzy_avoid.errors import CliError
from sim_node.world import load_world, world_names, world_path


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "world",
        help="list, check and draw simulator worlds",
        description="Simulator worlds: YAML files of walls, circles and polygons with named "
        "start poses and goals (docs/worlds.md). NAME is a shipped world "
        "(see `fuzzy-avoid world list`) or a path to a .yaml file.",
    )
    wsub = p.add_subparsers(dest="world_command", metavar="ACTION", parser_class=type(p))

    lp = wsub.add_parser("list", help="the shipped worlds, one per line")
    lp.set_defaults(func=_list)

    sp = wsub.add_parser("show", help="what a world holds: bounds, obstacles, starts, goals")
    sp.add_argument("world", metavar="NAME|PATH")
    sp.set_defaults(func=_show)

    cp = wsub.add_parser("check", help="validate world files (exit 1 on the first error)")
    cp.add_argument("worlds", metavar="NAME|PATH", nargs="+")
    cp.set_defaults(func=_check)

    pp = wsub.add_parser("plot", help="draw a world to a PNG")
    pp.add_argument("world", metavar="NAME|PATH")
    pp.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.png",
                    help="where to write the picture")
    pp.add_argument("--dpi", type=int, default=120, help="resolution (default 120)")
    pp.set_defaults(func=_plot)

    def _no_action(_args: argparse.Namespace) -> int:
        p.print_help()
        return 2

    p.set_defaults(func=_no_action)


def _list(_args: argparse.Namespace) -> int:
    for name in world_names():
        w = load_world(name)
        xmin, ymin, xmax, ymax = w.bounds
        print(f"{name:12s} {xmax - xmin:g} x {ymax - ymin:g} m, {w.obstacle_count:2d} obstacles,"
              f" starts: {', '.join(w.starts)}"
              + (f"; goals: {', '.join(w.goals)}" if w.goals else "")
              + (f"  -- {w.description}" if w.description else ""))
    return 0


def _show(args: argparse.Namespace) -> int:
    w = load_world(args.world)
    print(f"world {w.name} ({world_path(args.world)})")
    if w.description:
        print(f"  {w.description}")
    print(f"  bounds: {list(w.bounds)} m (closed by four walls)")
    print(f"  walls: {w.wall_count - 4}, circles: {len(w.circles)}, polygons: "
          f"{len(w.polygons)}, segments in total: {len(w.segments)}")
    for name, (x, y, theta) in w.starts.items():
        print(f"  start {name}: x={x:g} m, y={y:g} m, theta={math.degrees(theta):g} deg")
    for name, (x, y) in w.goals.items():
        print(f"  goal {name}: x={x:g} m, y={y:g} m")
    return 0


def _check(args: argparse.Namespace) -> int:
    for item in args.worlds:
        w = load_world(item)
        print(f"{item}: ok ({w.obstacle_count} obstacles, {len(w.starts)} starts, "
              f"{len(w.goals)} goals)")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from fuzzy_avoid.plots.world import save_world_png

    if args.output.suffix.lower() != ".png":
        raise CliError(f"{args.output}: the output must be a .png file", code=2)
    w = load_world(args.world)
    out = save_world_png(w, args.output, dpi=args.dpi)
    print(out)
    return 0
