"""The map as a flat picture (Pillow only, no PyBullet), in the colours of the GIF.

White corridor, red crowded passage, blue start and destination, a yellow star on each
landmark, near-black obstacles, thin grey grid lines, and optionally each cell's id (the
"grid 12" every explanation speaks of), the planned route and the robot. Used where a
map must be shown without a physics client: the Gymnasium grid environment's
``rgb_array`` frames and the study's map pictures.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from navexplain.planning import CellKind, GridMap
from navexplain.sim.render import _font, _rgb
from navexplain.sim.scene import COLOURS, star_outline
from PIL import Image, ImageDraw

__all__ = ["ROBOT", "ROUTE", "map_picture"]

#: The robot's disc and the route line (as in the GIF: a dark disc, a blue route).
ROBOT = (40, 40, 48)
ROUTE = (40, 110, 230)

_TILE = {
    CellKind.CROWDED: "crowded",
    CellKind.START: "endpoint",
    CellKind.DESTINATION: "endpoint",
    CellKind.OBSTACLE: "obstacle",
}


def _cell_box(grid_map: GridMap, cell: int, cell_px: int) -> tuple[int, int, int, int]:
    row, col = grid_map.row_col(cell)
    return col * cell_px, row * cell_px, (col + 1) * cell_px, (row + 1) * cell_px


def _centre(grid_map: GridMap, cell: int, cell_px: int) -> tuple[float, float]:
    left, top, right, bottom = _cell_box(grid_map, cell, cell_px)
    return (left + right) / 2, (top + bottom) / 2


def map_picture(grid_map: GridMap, cell_px: int = 48, *, numbers: bool = True,
                route: Sequence[int] = (), robot: int | None = None) -> Image.Image:
    """The map drawn top-down, north up, ``cell_px`` pixels a cell (RGB image).

    Args:
        grid_map: the map.
        cell_px: the side of a cell in pixels (at least 8; numbers need about 20).
        numbers: write each free cell's id in its top-left corner.
        route: cells to join with the route line, in order (e.g. the nominal route).
        robot: the cell to draw the robot in, if any.

    Example:
        >>> from navexplain.planning import load_map
        >>> map_picture(load_map("paper"), 40).size
        (200, 200)
    """
    if cell_px < 8:
        raise ValueError(f"cell_px must be at least 8, got {cell_px}")
    image = Image.new("RGB", (grid_map.num_cols * cell_px, grid_map.num_rows * cell_px),
                      _rgb(COLOURS["corridor"]))
    draw = ImageDraw.Draw(image)
    grid_line = _rgb(COLOURS["grid"])
    for cell in range(grid_map.num_cells):
        kind = grid_map.kind(cell)
        box = _cell_box(grid_map, cell, cell_px)
        fill = _rgb(COLOURS[_TILE[kind]]) if kind in _TILE else None
        draw.rectangle(box, fill=fill, outline=grid_line)
        if kind is CellKind.LANDMARK:
            centre = np.asarray(_centre(grid_map, cell, cell_px))
            star = star_outline(0.38 * cell_px) * np.array([1.0, -1.0]) + centre  # y down
            draw.polygon([tuple(point) for point in star], fill=_rgb(COLOURS["landmark"]))
    if len(route) > 1:
        draw.line([_centre(grid_map, cell, cell_px) for cell in route], fill=ROUTE,
                  width=max(2, cell_px // 12), joint="curve")
    if robot is not None:
        x, y = _centre(grid_map, robot, cell_px)
        radius = 0.3 * cell_px
        draw.ellipse((x - radius, y - radius, x + radius, y + radius), fill=ROBOT,
                     outline=(255, 255, 255), width=max(1, cell_px // 24))
    if numbers and cell_px >= 16:
        font = _font(max(8, cell_px // 4))
        for cell in range(grid_map.num_cells):
            kind = grid_map.kind(cell)
            if kind is CellKind.OBSTACLE:
                continue
            left, top, _, _ = _cell_box(grid_map, cell, cell_px)
            on_dark = kind in (CellKind.CROWDED, CellKind.START, CellKind.DESTINATION)
            draw.text((left + 3, top + 2), str(cell), font=font,
                      fill=(255, 255, 255) if on_dark else (70, 72, 80))
    return image
