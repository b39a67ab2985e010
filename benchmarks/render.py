"""Frames per second of dhkin_envs.render against matplotlib's Agg canvas drawing the same scene.

Each frame builds its scene from plain arrays and draws it (what an env's ``render()`` does),
cycling through 16 arm configurations. The peer is matplotlib at its fastest: one figure made
once, its artists updated with ``set_data`` each frame, drawn on the Agg canvas and copied out
as an (H, W, 3) array. Pillow and Agg both draw on one core.

The ratio is matplotlib's wall time over ours, paired per repeat (benchmarks/_timing.py). On a
shared machine wall times fall with the load, so the table also gives fps by process CPU time.

Run: ``PYTHONPATH=src:envs python benchmarks/render.py [--size 480] [--repeats 15]``
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np
import torch

import dhkin
from _timing import interleaved, paired_ratio
from dhkin_envs.render import PlanarScene, SpatialScene, render_frame

K = 16  # configurations cycled through


def planar_states() -> dict[str, np.ndarray]:
    robot = dhkin.load_robot("planar2r")
    g = torch.Generator().manual_seed(0)
    q = (torch.rand(K, 2, generator=g, dtype=torch.float64) * 2 - 1) * math.pi
    frames = robot.fk_all(q)
    return {"origins": frames[..., :2, 3].numpy(), "tip": frames[:, -1, :2, 3].numpy()}


def tool_path(m: int) -> np.ndarray:
    """(m, 2) tool positions along a smooth joint path (what a trail holds)."""
    s = torch.linspace(0.0, 1.0, m, dtype=torch.float64)[:, None]
    q = torch.tensor([-0.4, 1.9], dtype=torch.float64) + s * torch.tensor([1.2, -0.8])
    return dhkin.load_robot("planar2r").fk(q)[:, :2, 3].numpy()


def grind_workpiece() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A convex arc of radius 8 cm, 15 cm long, 1 mm cells, half of its layer removed."""
    k = 150
    center = np.array([0.78, 0.15])
    ang = np.linspace(math.pi - 0.94, math.pi + 0.94, k)
    normals = np.stack((np.cos(ang), np.sin(ang)), axis=1)
    work = center + 0.08 * normals
    material = np.where(np.arange(k) < k // 2, 0.0, 0.002)
    return work, normals, material


def puma_states() -> dict[str, np.ndarray]:
    robot = dhkin.load_robot("puma560")
    g = torch.Generator().manual_seed(1)
    lo, hi = (torch.as_tensor(robot.qlim[:, i]) for i in (0, 1))
    q = lo + (hi - lo) * torch.rand(K, 6, generator=g, dtype=torch.float64)
    frames = robot.fk_all(q)
    return {
        "origins": frames[..., :3, 3].numpy(),
        "axes": robot.fk(q)[..., :3, :3].numpy(),
    }


def contenders(size: int) -> dict[str, dict[str, object]]:
    p = planar_states()
    trail = tool_path(200)
    goal = np.array([0.3, -0.6])
    work, normals, material = grind_workpiece()
    s = puma_states()
    goal3 = np.array([0.4, 0.3, 0.2])
    i = {"planar": 0, "grind": 0, "puma": 0, "mpl": 0, "mpl3d": 0}

    def reach() -> object:
        k = i["planar"] = (i["planar"] + 1) % K
        return render_frame(
            PlanarScene(origins=p["origins"][k], goal=goal, trail=trail[:50], size=(size, size))
        )

    def grind() -> object:
        k = i["grind"] = (i["grind"] + 1) % K
        return render_frame(
            PlanarScene(
                origins=p["origins"][k], tool=p["tip"][k] * 1.1, disc_radius=0.01, trail=trail,
                workpiece=work, normals=normals, material=material, size=(size, size),
            )
        )  # fmt: skip

    def puma() -> object:
        k = i["puma"] = (i["puma"] + 1) % K
        return render_frame(
            SpatialScene(
                origins=s["origins"][k], tool_axes=s["axes"][k], goal=goal3,
                goal_axes=np.eye(3), size=(size, size),
            )
        )  # fmt: skip

    mpl2d = matplotlib_planar(size, p, goal, trail[:50], i)
    mpl3d = matplotlib_spatial(size, s, goal3, i)
    return {
        "PlanarScene (reach)": {"ours": reach, "peer": mpl2d},
        "PlanarScene (grind)": {"ours": grind, "peer": mpl2d},
        "SpatialScene (PUMA)": {"ours": puma, "peer": mpl3d},
    }


def matplotlib_planar(size, p, goal, trail, i):  # type: ignore[no-untyped-def]
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size / 100, size / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(-1.1, 1.1)
    ax.set_ylim(-1.1, 1.1)
    ax.set_aspect("equal")
    ax.grid(True, color="0.88")
    ax.plot(trail[:, 0], trail[:, 1], color="C0", lw=1.5)
    (links,) = ax.plot([], [], "-o", color="#3a5c96", lw=9, ms=12, mfc="#20222c")
    ax.plot([goal[0]], [goal[1]], "o", color="#24a848", ms=10)

    def frame() -> np.ndarray:
        k = i["mpl"] = (i["mpl"] + 1) % K
        links.set_data(p["origins"][k][:, 0], p["origins"][k][:, 1])
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    return frame


def matplotlib_spatial(size, s, goal, i):  # type: ignore[no-untyped-def]
    import importlib

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    importlib.import_module("mpl_toolkits.mplot3d")
    fig = Figure(figsize=(size / 100, size / 100), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1), projection="3d")
    ax.set_proj_type("ortho")
    ax.view_init(elev=25, azim=-60)
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_zlim(-0.65, 1)
    (links,) = ax.plot([], [], [], "-o", color="#3a5c96", lw=6, ms=8, mfc="#20222c")
    ax.plot([goal[0]], [goal[1]], [goal[2]], "o", color="#24a848", ms=10)

    def frame() -> np.ndarray:
        k = i["mpl3d"] = (i["mpl3d"] + 1) % K
        o = s["origins"][k]
        links.set_data_3d(o[:, 0], o[:, 1], o[:, 2])
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    return frame


def cpu_seconds(fn, repeats: int, n: int = 50) -> float:  # type: ignore[no-untyped-def]
    """Median CPU seconds per call (process time: less hurt by a shared, loaded machine)."""
    samples = []
    for _ in range(repeats):
        t0 = time.process_time()
        for _ in range(n):
            fn()
        samples.append((time.process_time() - t0) / n)
    return statistics.median(samples)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=480)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    size = args.size
    print(f"frames {size}x{size} RGB uint8, one thread, median of {args.repeats} repeats")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    head = ("scene", "ours fps", "ours fps (CPU)", "matplotlib fps", "mpl fps (CPU)", "ratio")
    print(f"{head[0]:<22}" + "".join(f"{h:>16}" for h in head[1:]))
    for name, pair in contenders(size).items():
        t = interleaved(pair, repeats=args.repeats, min_time=0.1)  # type: ignore[arg-type]
        ours, peer = (statistics.median(t[k]) for k in ("ours", "peer"))
        ratio = paired_ratio(t["peer"], t["ours"])
        cpu = [
            cpu_seconds(pair[k], max(3, args.repeats // 3), n)
            for k, n in (("ours", 50), ("peer", 5))
        ]
        row = (1 / ours, 1 / cpu[0], 1 / peer, 1 / cpu[1])
        print(f"{name:<22}" + "".join(f"{v:>16.0f}" for v in row) + f"{ratio:>15.1f}x")


if __name__ == "__main__":
    main()
