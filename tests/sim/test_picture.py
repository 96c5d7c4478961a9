"""The flat map picture: each cell in its kind's colour, ids written, route and robot drawn."""

import numpy as np
from navexplain.planning import load_map
from navexplain.sim.picture import map_picture, map_png

SIDE = 40


def pixel(image, grid_map, cell, dx=0.5, dy=0.75):
    row, col = grid_map.row_col(cell)
    return tuple(np.asarray(image)[int((row + dy) * SIDE), int((col + dx) * SIDE)])


def test_cells_have_their_kinds_colours_and_ids():
    grid_map = load_map("paper")
    image = map_picture(grid_map, SIDE)
    assert pixel(image, grid_map, 13) == (217, 41, 38)     # crowded: red
    assert pixel(image, grid_map, 7) == (26, 26, 31)       # obstacle: near-black
    assert pixel(image, grid_map, 0) == (255, 255, 255)    # corridor: white
    assert pixel(image, grid_map, 20, dy=0.9) == (41, 97, 219)  # start: blue
    corner = np.asarray(image)[2:14, 3:20]                 # cell 0's id, dark ink on white
    assert (corner.sum(axis=2) < 400).any()
    landmark = pixel(image, grid_map, 12, dy=0.55)
    assert landmark[0] > 200 and landmark[2] < 100           # the yellow star


def test_route_and_robot_are_drawn_and_png_round_trips():
    grid_map = load_map("paper")
    plain = np.asarray(map_picture(grid_map, SIDE))
    drawn = np.asarray(map_picture(grid_map, SIDE, route=[20, 21, 22], robot=22))
    assert (plain != drawn).any()
    assert pixel(drawn, grid_map, 22, dy=0.5) == (40, 40, 48)  # the robot's disc
    assert map_png(grid_map)[:8] == b"\x89PNG\r\n\x1a\n"
