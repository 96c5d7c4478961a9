"""The GIF's marks: the robot with its heading, pushes, slippery floor, contact, the inset."""

import math

import numpy as np
import pybullet as p
import pytest
from navexplain.planning import CellKind, load_map
from navexplain.sim.marks import MIN_ROBOT_PIXELS, RobotMarks
from navexplain.sim.render import INSET_HALF_SIZE, Renderer
from navexplain.sim.scene import build_scene, cell_center

#: The marks' colours; the slippery tint as it shows over the white corridor floor.
PUSH_RED, FLASH_YELLOW, SLIPPERY_TINT = (220, 30, 40), (255, 214, 0), (190, 218, 255)


def count(frame: np.ndarray, colour, box=None) -> int:
    """Pixels of ``frame`` (optionally within ``box`` = rows, columns slices) near ``colour``."""
    region = frame if box is None else frame[box]
    return int((np.abs(region.astype(int) - colour).sum(axis=2) < 40).sum())


@pytest.fixture(scope="module", params=["paper", "hospital"])
def renderer(request):
    client = p.connect(p.DIRECT)
    scene = build_scene(client, load_map(request.param))
    yield Renderer(scene, [scene.grid_map.start], width=480)
    p.disconnect(client)


def capture(renderer, **marks):
    """A frame with the robot on the first corridor cell (white floor), facing east."""
    grid_map = renderer.scene.grid_map
    x, y = cell_center(grid_map, grid_map.cells_of_kind(CellKind.CORRIDOR)[0])
    return renderer.capture((x, y), [(x, y)], "", "step 1", RobotMarks(x, y, 0.0, **marks))


def test_each_cause_has_its_mark(renderer):
    plain = capture(renderer)
    pushed = capture(renderer, active=("push_left",), push_direction=math.pi / 2)
    slippery = capture(renderer, active=("traction_loss",))
    touching = capture(renderer, contact=True)
    assert count(pushed, PUSH_RED) > count(plain, PUSH_RED) + 30
    assert count(touching, FLASH_YELLOW) > count(plain, FLASH_YELLOW) + 30
    assert count(slippery, SLIPPERY_TINT) > count(plain, SLIPPERY_TINT) + 100


def test_the_robot_is_drawn_at_least_24_pixels_across(renderer):
    frame = capture(renderer)
    orange = np.abs(frame.astype(int) - (242, 140, 26)).sum(axis=2) < 60
    rows = np.flatnonzero(orange.any(axis=1))
    # the orange fill inside a dark outline of 1 to 3 pixels
    assert rows.size and rows[-1] - rows[0] + 1 >= MIN_ROBOT_PIXELS - 4


def test_a_big_map_gets_an_inset_of_the_robots_neighbourhood(renderer):
    grid_map = renderer.scene.grid_map
    frame = capture(renderer)
    top_right = (slice(renderer.view_top, renderer.view_top + 200), slice(280, 480))
    orange = np.abs(frame[top_right].astype(int) - (242, 140, 26)).sum(axis=2) < 60
    if max(grid_map.num_rows, grid_map.num_cols) > 8:
        # the inset shows the robot at its true size, 0.35 m across
        rows = np.flatnonzero(orange.any(axis=1))
        assert rows.size and rows[-1] - rows[0] + 1 >= MIN_ROBOT_PIXELS - 4
        assert INSET_HALF_SIZE < 2
    else:
        assert not orange.any()  # a small map is framed whole, without an inset
