"""`fuzzy-avoid world list|show|check|plot`."""

from __future__ import annotations

import subprocess
from pathlib import Path

from conftest import exe


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*exe("fuzzy-avoid"), "world", *args], capture_output=True,
                          text=True, timeout=120)


def test_plot_every_shipped_world_to_png(tmp_path: Path) -> None:
    listing = run("list")
    assert listing.returncode == 0, listing.stderr
    names = [line.split()[0] for line in listing.stdout.splitlines()]
    assert {"rooms", "rl_arena", "corridor", "lab_l4", "course_0", "course_9"} <= set(names)
    for name in ("rooms", "course_9"):
        out = tmp_path / f"{name}.png"
        res = run("plot", name, "-o", str(out))
        assert res.returncode == 0, res.stderr
        assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


def test_plot_and_check_a_path(tmp_path: Path) -> None:
    world = tmp_path / "mine.yaml"
    world.write_text("bounds: [0, 0, 3, 3]\ncircles: [[1.5, 1.5, 0.3]]\n"
                     "starts: {s: {x: 0.5, y: 0.5, theta_deg: 45}}\n")
    assert run("check", str(world)).stdout.startswith(f"{world}: ok (1 obstacles")
    shown = run("show", str(world))
    assert "start s: x=0.5 m, y=0.5 m, theta=45 deg" in shown.stdout
    out = tmp_path / "sub" / "mine.png"
    assert run("plot", str(world), "-o", str(out)).returncode == 0 and out.is_file()


def test_errors_are_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("bounds: [0, 0, 3, 3]\ncircles: [[1.5, 1.5, -0.3]]\n"
                   "starts: {s: {x: 0.5, y: 0.5, theta_deg: 45}}\n")
    for args in (("check", str(bad)), ("plot", str(bad), "-o", str(tmp_path / "x.png")),
                 ("plot", "nowhere", "-o", str(tmp_path / "x.png"))):
        res = run(*args)
        assert res.returncode == 1, res
        assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert f"{bad}: circles[0].r: must be > 0" in run("check", str(bad)).stderr
    assert run("plot", "rooms", "-o", str(tmp_path / "x.jpg")).returncode == 2
