"""Benchmarks of the frames and the GIF: the renderer's cost floor and what sits on top.

Measured in this run, on this machine, at the demo's 480-pixel width:
    * ``getCameraImage``: one map view of the paper map with the robot in it, the CPU
      renderer (``ER_TINY_RENDERER``) - the floor under every frame;
    * composition: ``Renderer.capture`` minus ``getCameraImage`` (trail, cell numbers,
      header, legend and caption pastes), per frame;
    * GIF: ``encode_gif`` plus the atomic write of the demo's frames, per frame;
    * scene: ``build_scene`` of a 50x50 map, goal under ``SCENE_GOAL_SECONDS``;
    * demo: ``navexplain demo`` in a fresh process (start-up included), against the floor
      of the same number of frames: goal within ``DEMO_RATIO_GOAL`` x the floor and under
      ``DEMO_GOAL_SECONDS``.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from navexplain.sim.bench import BenchOptions, Row, verdict

__all__ = ["DEMO_GOAL_SECONDS", "DEMO_RATIO_GOAL", "SCENE_GOAL_SECONDS", "TITLE", "WIDTH",
           "rows"]

TITLE = "Frames and GIF at 480 px: the CPU renderer's floor, composition, encoding, the demo"

#: Frame width of the demo and of these measurements, in pixels.
WIDTH = 480
#: The whole demo: at most this multiple of its frames' rendering floor, and this wall time.
DEMO_RATIO_GOAL = 1.5
DEMO_GOAL_SECONDS = 8.0
#: Building the scene of a 50x50 map must take less than this, in seconds.
SCENE_GOAL_SECONDS = 1.0
#: Frames timed when ``--repeat`` is not given, and frames per route step.
_FRAMES = 60
_FRAMES_PER_STEP = 8


def rows(options: BenchOptions) -> Iterator[Row]:
    """Rows: camera image, composition, GIF, 50x50 scene, then the demo against its floor."""
    import pybullet as p
    from navexplain.sim.execution import FRAME_INTERVAL

    frames = options.repeat or _FRAMES
    client = p.connect(p.DIRECT)
    try:
        renderer, robot, route = _paper_renderer(client)
        renderer.render_view()  # warm-up
        views, compositions, captured, trail = [], [], [], []
        # The robot drives the route, _FRAMES_PER_STEP frames and one caption a step.
        for number in range(frames):
            step, fraction = divmod(number / _FRAMES_PER_STEP, 1.0)
            leg = int(step) % (len(route) - 1)
            (x0, y0), (x1, y1) = route[leg], route[leg + 1]
            x, y = x0 + fraction * (x1 - x0), y0 + fraction * (y1 - y0)
            p.resetBasePositionAndOrientation(robot, [x, y, 0.06], [0, 0, 0, 1],
                                              physicsClientId=client)
            trail.append((x, y))
            began = time.perf_counter()
            renderer.render_view()
            rendered = time.perf_counter()
            captured.append(renderer.capture(
                (x, y), trail, f"The robot moves along the route in step {leg + 1}.",
                f"step {leg + 1} of {len(route) - 1}"))
            done = time.perf_counter()
            views.append(rendered - began)
            compositions.append((done - rendered) - (rendered - began))
    finally:
        p.disconnect(client)
    floor, composition = statistics.median(views), statistics.median(compositions)
    view = f"{renderer.camera.width}x{renderer.camera.height}"
    yield Row("getCameraImage", view, floor,
              note=f"per frame, TinyRenderer, paper map and robot, median of {frames}")
    yield Row("frame composition", f"{WIDTH}x{renderer.height}", composition,
              note=f"per frame on top of getCameraImage ({composition / floor:.0%} of it), "
                   f"median of {frames} paired frames")
    yield _gif_row(captured, 1.0 / FRAME_INTERVAL)
    yield _scene_row()
    yield from _demo_rows(FRAME_INTERVAL)


def _paper_renderer(client: int):
    """A 480-pixel renderer of the paper map's shortest route, with the robot.

    Returns ``(renderer, robot body id, the route's cell centres)``.
    """
    import pybullet as p
    from navexplain.assets import asset_path
    from navexplain.planning import GridMDP, Objective, load_map, nominal_route, solve
    from navexplain.sim.render import Renderer
    from navexplain.sim.scene import build_scene, cell_center

    grid_map = load_map("paper")
    plan = solve(GridMDP(grid_map), Objective.SHORTEST)
    scene = build_scene(client, grid_map)
    x, y = cell_center(grid_map, grid_map.start)
    robot = p.loadURDF(str(asset_path("robot/diffbot.urdf")), [x, y, 0.06],
                       physicsClientId=client)
    route = [step.cell for step in nominal_route(plan.mdp, plan.policy)]
    renderer = Renderer(scene, route, width=WIDTH, title="paper map")
    return renderer, robot, [cell_center(grid_map, cell) for cell in route]


def _gif_row(frames: list, fps: float) -> Row:
    """Encoding and atomically writing ``frames`` as a GIF."""
    from navexplain.sim.gif import write_gif

    with tempfile.TemporaryDirectory() as folder:
        began = time.perf_counter()
        summary = write_gif(Path(folder) / "run.gif", frames, fps=fps)
        seconds = time.perf_counter() - began
    return Row("GIF encode + write", f"{len(frames)} frames", seconds,
               note=f"{1e3 * seconds / len(frames):.1f} ms per frame, "
                    f"{summary.size_bytes / 1024:.0f} KiB, {summary.frames} stored")


def _scene_row() -> Row:
    """Building the scene of a 50x50 map with 15 % obstacles."""
    import numpy as np
    import pybullet as p
    from navexplain.planning import parse_map
    from navexplain.sim.scene import build_scene

    generator = np.random.default_rng(0)
    symbols = generator.choice(list(".x#"), size=(50, 50), p=[0.75, 0.10, 0.15])
    symbols[-1, 0], symbols[0, -1], symbols[25, 25] = "S", "D", "L"
    layout = "\n".join(" ".join(row) for row in symbols)
    grid_map = parse_map(f'layout = """\n{layout}\n"""\n', "random 50x50")
    client = p.connect(p.DIRECT)
    try:
        began = time.perf_counter()
        scene = build_scene(client, grid_map)
        seconds = time.perf_counter() - began
    finally:
        p.disconnect(client)
    return Row("build_scene", "50x50", seconds,
               goal=f"< {SCENE_GOAL_SECONDS:.0f} s: {verdict(seconds < SCENE_GOAL_SECONDS)}",
               note=f"{len(scene.body_ids)} bodies ({len(scene.obstacles)} obstacles)")


def _demo_rows(frame_interval: float) -> Iterator[Row]:
    """``navexplain demo`` in a fresh process, against rendering as many views alone.

    The frame count comes from the GIF: every captured frame adds one frame interval to
    its play time (still frames are merged, not dropped), the last adds the hold too. The
    floor is then the time of that many ``getCameraImage`` calls of the paper map with the
    robot, in this process.
    """
    import pybullet as p
    from navexplain.sim.gif import DEFAULT_HOLD_SECONDS
    from PIL import Image

    with tempfile.TemporaryDirectory() as folder:
        began = time.perf_counter()
        completed = subprocess.run([sys.executable, "-m", "navexplain", "demo", "--out", folder],
                                   capture_output=True, text=True, check=False)
        wall = time.perf_counter() - began
        gif_path = Path(folder) / "run.gif"
        if completed.returncode != 0 or not gif_path.exists():
            last = (completed.stderr.strip().splitlines() or ["no output"])[-1]
            yield Row("demo", "paper", None, note=f"failed (exit {completed.returncode}): {last}")
            return
        with Image.open(gif_path) as gif:
            play_ms = 0
            for index in range(gif.n_frames):
                gif.seek(index)
                play_ms += gif.info["duration"]
    captured = round((play_ms / 1000 - DEFAULT_HOLD_SECONDS) / frame_interval)
    yield Row("demo (fresh process)", f"{captured} frames", wall,
              goal=f"< {DEMO_GOAL_SECONDS:.0f} s: {verdict(wall < DEMO_GOAL_SECONDS)}",
              note="dialogue, physics, frames, GIF and start-up")
    client = p.connect(p.DIRECT)
    try:
        renderer, _, _ = _paper_renderer(client)
        began = time.perf_counter()
        for _ in range(captured):
            renderer.render_view()
        floor = time.perf_counter() - began
    finally:
        p.disconnect(client)
    ratio = wall / floor
    yield Row("demo render floor", f"{captured} frames", floor,
              goal=f"<= {DEMO_RATIO_GOAL}x: {verdict(ratio <= DEMO_RATIO_GOAL)}",
              note=f"the demo took {ratio:.2f}x the time of its {captured} views alone")
