import math

import pybullet as p
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from navexplain.planning import Action, CellKind, bundled_map_names, load_map, parse_map
from navexplain.sim.scene import (
    COLOURS,
    FLOOR_LATERAL_FRICTION,
    OBSTACLE_HEIGHT,
    WALL_THICKNESS,
    action_heading,
    build_scene,
    cell_at,
    cell_center,
)

MAP_NAMES = bundled_map_names()


@pytest.fixture
def client():
    client = p.connect(p.DIRECT)
    yield client
    p.disconnect(client)


def ray_hit(client, start, end):
    body, _, fraction, position, _ = p.rayTest(start, end, physicsClientId=client)[0]
    return body, fraction, position


@pytest.mark.parametrize("name", MAP_NAMES)
def test_scene_bodies_of_every_bundled_map(client, name):
    grid_map = load_map(name)
    scene = build_scene(client, grid_map)
    obstacle_cells = grid_map.cells_of_kind(CellKind.OBSTACLE)
    assert tuple(scene.obstacles) == obstacle_cells
    assert len(scene.walls) == 4
    assert len(scene.stars) == (1 if grid_map.landmarks else 0)
    # Corridor cells are the bare white floor: no tile.
    expected_colours = {"endpoint"} | ({"crowded"} if grid_map.crowded_mask.any() else set())
    assert set(scene.tiles) == expected_colours
    assert all(len(bodies) == 1 for bodies in scene.tiles.values())
    # Every body the scene lists exists, and the scene created nothing else.
    assert p.getNumBodies(physicsClientId=client) == len(scene.body_ids)
    assert sorted(scene.body_ids) == sorted(
        p.getBodyUniqueId(i, physicsClientId=client)
        for i in range(p.getNumBodies(physicsClientId=client)))


@pytest.mark.parametrize("name", MAP_NAMES)
def test_tile_colours_follow_figure_2(client, name):
    scene = build_scene(client, load_map(name))
    for colour, bodies in scene.tiles.items():
        visual = p.getVisualShapeData(bodies[0], physicsClientId=client)[0]
        assert visual[7] == pytest.approx(COLOURS[colour], abs=1e-6)
    for cell, body in scene.obstacles.items():
        visual = p.getVisualShapeData(body, physicsClientId=client)[0]
        assert visual[7] == pytest.approx(COLOURS["obstacle"], abs=1e-6), cell
    if scene.stars:
        star = p.getVisualShapeData(scene.stars[0], physicsClientId=client)[0]
        assert star[7] == pytest.approx(COLOURS["landmark"], abs=1e-6)


def test_colours_are_those_of_the_paper():
    red, green, blue = COLOURS["crowded"][:3]
    assert red > 0.8 > 0.2 > max(green, blue)
    assert COLOURS["endpoint"][2] > 0.8 > 0.4 > COLOURS["endpoint"][0]
    assert COLOURS["corridor"] == (1.0, 1.0, 1.0, 1.0)
    assert max(COLOURS["obstacle"][:3]) < 0.15


@pytest.mark.parametrize("name", MAP_NAMES)
def test_obstacles_and_walls_collide_and_the_floor_carries(client, name):
    grid_map = load_map(name)
    scene = build_scene(client, grid_map)
    for cell, body in scene.obstacles.items():
        x, y = cell_center(grid_map, cell)
        hit_body, _, position = ray_hit(client, [x, y, 2.0], [x, y, -1.0])
        assert hit_body == body
        assert position[2] == pytest.approx(OBSTACLE_HEIGHT)
    x, y = cell_center(grid_map, grid_map.start)
    hit_body, _, position = ray_hit(client, [x, y, 2.0], [x, y, -1.0])
    assert hit_body == scene.floor
    assert position[2] == pytest.approx(0.0, abs=1e-6)
    width, height = scene.size
    # Horizontal rays at wheel height leaving the map on each side meet the border wall.
    for target in ([x, height + 1.0, 0.1], [x, -1.0, 0.1], [width + 1.0, y, 0.1],
                   [-1.0, y, 0.1]):
        wall_ray = p.rayTestBatch([[x, y, 0.1]], [target], physicsClientId=client)[0]
        assert wall_ray[0] in (*scene.walls, *scene.obstacles.values())
    hit_body, _, position = ray_hit(client, [-2.0, y, 0.1], [x, y, 0.1])
    assert hit_body == scene.walls[3]
    assert position[0] == pytest.approx(-WALL_THICKNESS)
    friction = p.getDynamicsInfo(scene.floor, -1, physicsClientId=client)[1]
    assert friction == pytest.approx(FLOOR_LATERAL_FRICTION)


def test_paper_cell_12_sits_in_the_middle_and_north_is_plus_y():
    grid_map = load_map("paper")
    assert cell_center(grid_map, 12) == (2.5, 2.5)
    assert cell_center(grid_map, 20) == (0.5, 0.5)  # the start, south-west corner
    assert cell_center(grid_map, 4) == (4.5, 4.5)  # the destination, north-east corner
    assert cell_center(grid_map, 7)[1] > cell_center(grid_map, 12)[1]  # row 1 north of row 2


@pytest.mark.parametrize("name", MAP_NAMES)
def test_cell_center_and_cell_at_round_trip_for_every_cell(name):
    grid_map = load_map(name)
    for cell in range(grid_map.num_cells):
        x, y = cell_center(grid_map, cell)
        assert cell_at(grid_map, x, y) == cell
        for dx, dy in ((-0.49, -0.49), (0.49, 0.49), (-0.49, 0.49), (0.49, -0.49)):
            assert cell_at(grid_map, x + dx, y + dy) == cell


@settings(max_examples=200, deadline=None)
@given(st.floats(-3, 12), st.floats(-3, 12))
def test_cell_at_is_the_cell_whose_square_holds_the_point(x, y):
    grid_map = load_map("paper")
    cell = cell_at(grid_map, x, y)
    if not (0 <= x < 5 and 0 <= y < 5):
        assert cell is None
    else:
        centre_x, centre_y = cell_center(grid_map, cell)
        assert abs(x - centre_x) <= 0.5
        assert abs(y - centre_y) <= 0.5


def test_non_square_maps_use_the_same_convention():
    grid_map = parse_map('layout = """\nS . . x\n. # . D\n"""\n', "two rows")
    assert cell_center(grid_map, 0) == (0.5, 1.5)
    assert cell_center(grid_map, 7) == (3.5, 0.5)
    assert cell_at(grid_map, 3.9, 1.9) == 3
    assert cell_at(grid_map, 4.0, 1.0) is None


def test_cell_center_rejects_a_cell_off_the_map():
    with pytest.raises(ValueError, match=r"cell 25 is not on the 5x5 map; expected 0 to 24"):
        cell_center(load_map("paper"), 25)


def test_headings_east_zero_north_half_pi():
    assert action_heading(Action.EAST) == 0.0
    assert action_heading(Action.NORTH) == pytest.approx(math.pi / 2)
    assert action_heading(Action.WEST) == pytest.approx(math.pi)
    assert action_heading(Action.SOUTH) == pytest.approx(-math.pi / 2)
    with pytest.raises(ValueError, match="stop has no heading"):
        action_heading(Action.STOP)


def test_a_big_map_is_a_handful_of_bodies_besides_its_obstacles(client):
    rows = [" ".join("#" if (r * 7 + c * 3) % 11 == 0 else "." for c in range(50))
            for r in range(50)]
    rows[0] = "S" + rows[0][1:]
    rows[-1] = rows[-1][:-1] + "D"
    grid_map = parse_map('layout = """\n' + "\n".join(rows) + '\n"""\n', "big")
    scene = build_scene(client, grid_map)
    assert len(scene.obstacles) == len(grid_map.cells_of_kind(CellKind.OBSTACLE))
    assert len(scene.body_ids) - len(scene.obstacles) <= 10
