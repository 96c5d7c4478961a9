import numpy as np
import pybullet as p
import pytest
from navexplain.planning import CellKind, load_map, parse_map
from navexplain.sim.camera import frame_camera
from navexplain.sim.render import ROUTE, TRAIL, Renderer, route_mesh, wrap_text
from navexplain.sim.render import scaled_font as font_of_size
from navexplain.sim.scene import COLOURS, build_scene, cell_center

#: The nominal shortest route of the paper map (SPEC reference values).
SHORTEST_ROUTE = (20, 21, 22, 17, 12, 13, 8, 9, 4)
#: Tops lit by ambient 0.62 + diffuse 0.42 * cos(angle to the light (0.25, -0.5, 1)).
TOP_LIGHT = 0.62 + 0.42 / np.linalg.norm([0.25, -0.5, 1.0])
CAPTION = "The robot tried to move north in grid 13 but slipped and stayed in grid 13."


def lit(colour):
    if colour == COLOURS["corridor"]:  # the bare floor: the renderer's white, unlit
        return np.full(3, 255.0)
    return np.array(colour[:3]) * 255 * TOP_LIGHT


@pytest.fixture(scope="module")
def paper_scene():
    client = p.connect(p.DIRECT)
    scene = build_scene(client, load_map("paper"))
    yield scene
    p.disconnect(client)


@pytest.fixture(scope="module")
def renderer(paper_scene):
    return Renderer(paper_scene, SHORTEST_ROUTE, width=480, title="paper map")


@pytest.fixture(scope="module")
def frame(renderer):
    trail = [cell_center(renderer.scene.grid_map, cell) for cell in (20, 21, 22)]
    return renderer.capture(trail[-1], trail, CAPTION, "step 3 of 9")


def view_pixel(renderer, frame, point):
    column, row = renderer.camera.project([point])[0]
    return frame[renderer.view_top + int(row), int(column)].astype(float)


def test_frame_size_and_layout(renderer, frame):
    assert frame.shape == (renderer.height, 480, 3)
    assert frame.dtype == np.uint8
    assert 0 < renderer.view_top < renderer.legend_top < renderer.caption_top < renderer.height
    assert renderer.legend_top - renderer.view_top == renderer.camera.height


def test_the_width_sets_the_scale(paper_scene):
    small = Renderer(paper_scene, SHORTEST_ROUTE, width=240)
    frame = small.capture((0.5, 0.5), [], CAPTION, "step 1 of 9")
    assert frame.shape == (small.height, 240, 3)
    bodies = p.getNumBodies(physicsClientId=paper_scene.client)
    small.remove_route()
    assert p.getNumBodies(physicsClientId=paper_scene.client) == bodies - 1
    assert small.route_bodies == ()


def test_tiles_show_their_kind_colour(renderer, frame):
    grid_map = renderer.scene.grid_map
    names = {CellKind.CORRIDOR: "corridor", CellKind.LANDMARK: "corridor",
             CellKind.CROWDED: "crowded", CellKind.START: "endpoint",
             CellKind.DESTINATION: "endpoint", CellKind.OBSTACLE: "obstacle"}
    for cell in range(grid_map.num_cells):
        x, y = cell_center(grid_map, cell)
        kind = grid_map.kind(cell)
        z = 0.5 if kind is CellKind.OBSTACLE else 0.0
        # South-east of the centre: clear of the route, the star, the trail and the labels.
        pixel = view_pixel(renderer, frame, (x + 0.3, y - 0.3, z))
        assert np.abs(pixel - lit(COLOURS[names[kind]])).max() <= 3, (cell, kind, pixel)


def test_route_is_drawn_through_the_cell_centres_and_the_page_around(renderer, frame):
    grid_map = renderer.scene.grid_map
    # Between grid 13 and grid 8 (north), and between 12 and 13 (east): the route's violet.
    for first, second in ((13, 8), (12, 13), (9, 4)):
        (x1, y1), (x2, y2) = cell_center(grid_map, first), cell_center(grid_map, second)
        point = ((3 * x1 + x2) / 4, (3 * y1 + y2) / 4, 0.006)
        assert np.abs(view_pixel(renderer, frame, point) - lit(ROUTE)).max() <= 3
    # A cell off the route shows no violet at its centre.
    off_route = view_pixel(renderer, frame, (*cell_center(grid_map, 24), 0.0))
    assert np.abs(off_route - lit(COLOURS["corridor"])).max() <= 3
    assert tuple(frame[renderer.view_top + 2, 2]) == (255, 255, 255)  # around the map


def test_trail_is_drawn_and_hidden_under_the_robot(renderer, frame):
    grid_map = renderer.scene.grid_map
    (x1, y1), (x2, _) = cell_center(grid_map, 20), cell_center(grid_map, 21)
    assert tuple(view_pixel(renderer, frame, ((x1 + x2) / 2, y1, 0.006))) == TRAIL
    # The robot stands at grid 22, the trail's end: no trail drawn on its centre.
    assert tuple(view_pixel(renderer, frame, (*cell_center(grid_map, 22), 0.006))) != TRAIL


def test_legend_shows_every_colour(renderer, frame):
    legend = frame[renderer.legend_top:renderer.caption_top].reshape(-1, 3)
    colours = {tuple(pixel) for pixel in np.unique(legend, axis=0)}
    for name in ("corridor", "crowded", "endpoint", "landmark", "obstacle"):
        assert tuple(round(255 * c) for c in COLOURS[name][:3]) in colours, name
    assert tuple(round(255 * c) for c in ROUTE[:3]) in colours
    assert TRAIL in colours


def test_caption_band_changes_with_the_caption_only(renderer, frame):
    band = slice(renderer.caption_top, renderer.height)
    same = renderer.capture((0.5, 0.5), [], CAPTION, "step 3 of 9")
    other = renderer.capture((0.5, 0.5), [], "The robot stops in grid 4.", "step 3 of 9")
    assert np.array_equal(frame[band], same[band])
    assert not np.array_equal(frame[band], other[band])
    # White text on the dark band.
    assert (frame[band] > 240).all(axis=2).sum() > 200


def test_step_label_changes_the_header(renderer, frame):
    header = slice(0, renderer.view_top)
    later = renderer.capture((0.5, 0.5), [], CAPTION, "step 9 of 9")
    assert not np.array_equal(frame[header], later[header])


def test_an_overlong_caption_keeps_the_band_size(renderer):
    sentence = " ".join(["The robot moves along the corridor in the landmark."] * 12)
    frame = renderer.capture((0.5, 0.5), [], sentence, "step 1 of 9")
    assert frame.shape == (renderer.height, 480, 3)


def test_wrap_text_breaks_between_words_within_the_width():
    font = font_of_size(16)
    lines = wrap_text(CAPTION, font, 300)
    assert " ".join(lines) == CAPTION
    assert len(lines) >= 2
    assert all(font.getlength(line) <= 300 for line in lines)
    assert wrap_text("unbreakable-word-longer-than-the-width", font, 20) == [
        "unbreakable-word-longer-than-the-width"]


def test_camera_projection_matches_the_rendered_image():
    client = p.connect(p.DIRECT)
    try:
        grid_map = parse_map('layout = """\nS . . . .\n. . . . D\n"""\n', "strip")
        scene = build_scene(client, grid_map)
        marker = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.05, 0.05, 0.05],
                                     rgbaColor=[0, 1, 0, 1], physicsClientId=client)
        p.createMultiBody(0, -1, marker, [3.7, 0.3, 0.05], physicsClientId=client)
        renderer = Renderer(scene, [], width=320)
        rgba, _ = renderer.render_view()
        column, row = renderer.camera.project([[3.7, 0.3, 0.1]])[0]
        red, green, blue = rgba[int(row), int(column), :3]
        assert green > 200 > 60 > max(red, blue)
    finally:
        p.disconnect(client)


def test_frame_camera_fits_the_whole_map_in_view(paper_scene):
    camera = frame_camera(paper_scene, 480)
    corners = [[x, y, z] for x in (-0.1, 5.1) for y in (-0.1, 5.1) for z in (0.0, 0.5)]
    pixels = camera.project(corners)
    assert (pixels >= 0).all()
    assert (pixels[:, 0] <= camera.width).all()
    assert (pixels[:, 1] <= camera.height).all()


def test_route_mesh_has_a_bar_and_an_arrow_per_step(paper_scene):
    vertices, triangles = route_mesh(paper_scene, SHORTEST_ROUTE)
    steps = len(SHORTEST_ROUTE) - 1
    assert len(triangles) == steps * (2 + 1)
    assert len(vertices) == steps * (4 + 3)
    assert route_mesh(paper_scene, [20, 20, 21])[1].shape == (3, 3)  # a repeat is skipped
    assert route_mesh(paper_scene, [20])[1].shape == (0, 3)


def test_renderer_rejects_a_tiny_width(paper_scene):
    with pytest.raises(ValueError, match="frame width 100 is too small; expected 160"):
        Renderer(paper_scene, SHORTEST_ROUTE, width=100)
