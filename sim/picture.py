"""The map as a flat picture (Pillow only, no PyBullet), in the colours of the GIF.

White corridor, red crowded passage, blue start and destination (marked S and D), a
yellow star on each landmark, near-black obstacles, grey grid lines (the colours of
``navexplain.sim.scene.COLOURS``, which the GIF's floor uses); every free cell numbered
with its id, the "grid 12" every explanation speaks of; optionally the planned route as
the GIF's purple line with an arrowhead, and the robot. Used where a map is shown
without a physics client: the study's map pictures and the Gymnasium grid environment's
``rgb_array`` frames.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

from navexplain.planning import CellKind, GridMap
from navexplain.sim.render import ROUTE, rgb8, scaled_font
from navexplain.sim.scene import COLOURS, star_outline
from PIL import Image, ImageDraw

__all__ = ["map_picture", "map_png"]

#: The picture's width in pixels when the map allows; cells stay between these sizes.
_TARGET_WIDTH, _MIN_CELL, _MAX_CELL = 480, 24, 60
_FILL = {CellKind.CORRIDOR: "corridor", CellKind.CROWDED: "crowded",
         CellKind.OBSTACLE: "obstacle", CellKind.START: "endpoint",
         CellKind.DESTINATION: "endpoint", CellKind.LANDMARK: "corridor"}
_DARK_INK, _LIGHT_INK = (40, 44, 52), (255, 255, 255)
_ROBOT = (40, 40, 48)


def _rgb(name: str) -> tuple[int, int, int]:
    """8-bit RGB of a ``COLOURS`` entry."""
    return rgb8(COLOURS[name])


def cell_side(grid_map: GridMap) -> int:
    """The side of a cell in pixels: about 480 px across, each cell 24 to 60 px."""
    return max(_MIN_CELL, min(_MAX_CELL, _TARGET_WIDTH // grid_map.num_cols))


def map_picture(grid_map: GridMap, side: int | None = None, *, route: Sequence[int] = (),
                robot: int | None = None) -> Image.Image:
    """The map drawn top-down, north up, ``side`` pixels a cell (default ``cell_side``).

    Args:
        grid_map: the map.
        side: the side of a cell in pixels (at least 12).
        route: the cells of a route, start first, drawn as a line with an arrowhead.
        robot: the cell to draw the robot in, if any.

    Example:
        >>> from navexplain.planning import load_map
        >>> map_picture(load_map("paper"), 40).size
        (201, 201)
    """
    side = cell_side(grid_map) if side is None else int(side)
    if side < 12:
        raise ValueError(f"a cell must be at least 12 pixels wide, got {side}")
    image = Image.new("RGB", (side * grid_map.num_cols + 1, side * grid_map.num_rows + 1),
                      _rgb("corridor"))
    draw = ImageDraw.Draw(image)
    font = scaled_font(max(9, side // 3))
    for cell in range(grid_map.num_cells):
        left, top = _corner(grid_map, cell, side)
        kind = grid_map.kind(cell)
        draw.rectangle((left, top, left + side, top + side), fill=_rgb(_FILL[kind]),
                       outline=_rgb("grid"))
        x, y = left + side / 2, top + side / 2
        if kind is CellKind.LANDMARK:
            outline = star_outline(side * 0.3)
            draw.polygon([(x + dx, y + side * 0.08 - dy) for dx, dy in outline],
                         fill=_rgb("landmark"), outline=_rgb("obstacle"))
        if kind is CellKind.OBSTACLE:
            continue
        ink = _LIGHT_INK if kind in (CellKind.CROWDED, CellKind.START,
                                     CellKind.DESTINATION) else _DARK_INK
        draw.text((left + 3, top + 2), str(cell), fill=ink, font=font)
        letter = {CellKind.START: "S", CellKind.DESTINATION: "D"}.get(kind)
        if letter:
            draw.text((x, y + side * 0.12), letter, fill=ink, font=scaled_font(max(10, side // 2)),
                      anchor="mm")
    if len(route) > 1:
        _draw_route(draw, [_centre(grid_map, cell, side) for cell in route], side)
    if robot is not None:
        x, y = _centre(grid_map, robot, side)
        radius = 0.3 * side
        draw.ellipse((x - radius, y - radius, x + radius, y + radius), fill=_ROBOT,
                     outline=_LIGHT_INK, width=max(1, side // 24))
    return image


def map_png(grid_map: GridMap, route: Sequence[int] = ()) -> bytes:
    """``map_picture`` (with ``route``, if any) as PNG bytes."""
    buffer = io.BytesIO()
    map_picture(grid_map, route=route).save(buffer, format="PNG", optimize=True)
    return buffer.getvalue()


def _corner(grid_map: GridMap, cell: int, side: int) -> tuple[int, int]:
    row, col = grid_map.row_col(cell)
    return col * side, row * side


def _centre(grid_map: GridMap, cell: int, side: int) -> tuple[float, float]:
    left, top = _corner(grid_map, cell, side)
    return left + side / 2, top + side / 2


def _draw_route(draw: ImageDraw.ImageDraw, points: list[tuple[float, float]],
                side: int) -> None:
    """A line through ``points`` (cell centres) with an arrowhead at its end."""
    colour = rgb8(ROUTE)
    draw.line(points, fill=colour, width=max(2, side // 10), joint="curve")
    (x0, y0), (x1, y1) = points[-2], points[-1]
    length = max(1e-9, ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5)
    ux, uy = (x1 - x0) / length, (y1 - y0) / length
    tip = (x1 - ux * side * 0.3, y1 - uy * side * 0.3)
    size = side * 0.22
    draw.polygon([tip, (tip[0] - ux * size - uy * size, tip[1] - uy * size + ux * size),
                  (tip[0] - ux * size + uy * size, tip[1] - uy * size - ux * size)],
                 fill=colour)
