"""The map as a PNG in the GIF's colours, every free cell numbered, the planned route drawn.

White corridor, red crowded passage, blue start and destination (marked S and D), a
yellow star on each landmark, near-black obstacles, grey grid lines: the colours of
``navexplain.sim.scene.COLOURS`` (which the GIF's floor uses), drawn with Pillow alone, so
the study server never imports PyBullet. The route is the GIF's purple line with an
arrowhead, from the start to the destination.
"""

from __future__ import annotations

import functools
import io

from navexplain.planning import CellKind, GridMap, Plan, nominal_route
from navexplain.sim.render import ROUTE
from navexplain.sim.scene import COLOURS, star_outline
from PIL import Image, ImageDraw, ImageFont

__all__ = ["map_png"]

#: The picture's width in pixels when the map allows; cells stay between these sizes.
_TARGET_WIDTH, _MIN_CELL, _MAX_CELL = 480, 24, 60
_FILL = {CellKind.CORRIDOR: "corridor", CellKind.CROWDED: "crowded",
         CellKind.OBSTACLE: "obstacle", CellKind.START: "endpoint",
         CellKind.DESTINATION: "endpoint", CellKind.LANDMARK: "corridor"}
_DARK_INK, _LIGHT_INK = (40, 44, 52), (255, 255, 255)


def _rgb(name_or_colour) -> tuple[int, int, int]:
    colour = COLOURS[name_or_colour] if isinstance(name_or_colour, str) else name_or_colour
    return tuple(round(255 * channel) for channel in colour[:3])


@functools.lru_cache(maxsize=8)
def _font(size: int) -> ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def map_png(grid_map: GridMap, plan: Plan | None = None) -> bytes:
    """The map (and the nominal route of ``plan``, when given) as PNG bytes."""
    side = max(_MIN_CELL, min(_MAX_CELL, _TARGET_WIDTH // grid_map.num_cols))
    image = Image.new("RGB", (side * grid_map.num_cols + 1, side * grid_map.num_rows + 1),
                      _rgb("corridor"))
    draw = ImageDraw.Draw(image)
    font = _font(max(9, side // 3))
    for cell in range(grid_map.num_cells):
        row, col = grid_map.row_col(cell)
        box = (col * side, row * side, (col + 1) * side, (row + 1) * side)
        kind = grid_map.kind(cell)
        draw.rectangle(box, fill=_rgb(_FILL[kind]), outline=_rgb("grid"))
        centre = (box[0] + side / 2, box[1] + side / 2)
        if kind is CellKind.LANDMARK:
            outline = star_outline(side * 0.3)
            draw.polygon([(centre[0] + x, centre[1] + side * 0.08 - y) for x, y in outline],
                         fill=_rgb("landmark"), outline=_rgb("obstacle"))
        if kind is CellKind.OBSTACLE:
            continue
        ink = _LIGHT_INK if kind in (CellKind.CROWDED, CellKind.START,
                                     CellKind.DESTINATION) else _DARK_INK
        draw.text((box[0] + 3, box[1] + 2), str(cell), fill=ink, font=font)
        letter = {CellKind.START: "S", CellKind.DESTINATION: "D"}.get(kind)
        if letter:
            draw.text((centre[0], centre[1] + side * 0.12), letter, fill=ink,
                      font=_font(max(10, side // 2)), anchor="mm")
    if plan is not None:
        _draw_route(draw, grid_map, plan, side)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=True)
    return buffer.getvalue()


def _draw_route(draw: ImageDraw.ImageDraw, grid_map: GridMap, plan: Plan, side: int) -> None:
    """The nominal route as a line through the cell centres, an arrowhead at its end."""
    points = []
    for step in nominal_route(plan.mdp, plan.policy):
        row, col = grid_map.row_col(step.cell)
        points.append((col * side + side / 2, row * side + side / 2))
    colour = _rgb(ROUTE)
    draw.line(points, fill=colour, width=max(2, side // 10), joint="curve")
    if len(points) >= 2:
        (x0, y0), (x1, y1) = points[-2], points[-1]
        length = max(1e-9, ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5)
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        tip = (x1 - ux * side * 0.3, y1 - uy * side * 0.3)
        size = side * 0.22
        draw.polygon([tip, (tip[0] - ux * size - uy * size, tip[1] - uy * size + ux * size),
                      (tip[0] - ux * size + uy * size, tip[1] - uy * size - ux * size)],
                     fill=colour)
