"""Off-screen frames of an execution: scene, route, trail, legend, step, caption.

Each frame shows the scene, the planned route, the robot's trail, a legend, a step counter
and a caption band with the current narration sentence.

Frame layout, top to bottom, all ``width`` pixels wide:
    header: the title on the left, the step label (e.g. "step 3 of 9") on the right;
    map view: ``pybullet.getCameraImage`` with the CPU renderer (``ER_TINY_RENDERER``, no
    display, no GPU) from a camera tilted ``camera.TILT_DEGREES`` off vertical, looking north,
    framing the whole map and its border;
    legend: the colours of the corridor, crowded passage, start / destination, landmark,
    obstacle, planned route and trail;
    caption band: the narration sentence, word-wrapped to at most ``CAPTION_LINES`` lines.

The planned route is scene geometry (a violet polyline through the cell centres with an
arrowhead on every step, a few millimetres above the tiles), so the robot drives over it
and obstacles hide it as they would. The trail and the cell numbers are drawn in image
space, after projecting world points with the camera's view and projection matrices.

Cost: ``getCameraImage`` is the floor of each frame; everything else is cached. The
header, legend and caption band images are drawn once per distinct text, and the cell
numbers are a static overlay, pasted per frame in a few small pieces. Around the map the
view keeps the renderer's white.

The module is somewhat over 400 lines because the frame's four bands share one layout
(sizes, fonts, margins, colours) and one cache; split apart they would pass it around.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Sequence

import numpy as np
from navexplain.planning import CellKind
from navexplain.sim.camera import Camera, cell_pixels, frame_camera, neighbourhood_camera
from navexplain.sim.marks import RobotMarks, draw_marks
from navexplain.sim.scene import COLOURS, OBSTACLE_HEIGHT, Scene, add_floor_mesh, star_outline
from PIL import Image, ImageDraw, ImageFont

__all__ = ["CAPTION_LINES", "ROUTE", "TRAIL", "Renderer", "rgb8", "route_mesh", "scaled_font",
           "wrap_text"]

#: Lines of narration the caption band holds; longer sentences get a smaller font.
CAPTION_LINES = 3
#: Colours of the frame around the map view, as 8-bit RGB.
LEGEND_BACKGROUND = (242, 243, 246)
INK = (52, 56, 64)
BAND = (30, 35, 45)
BAND_TEXT = (250, 250, 250)
ACCENT = (255, 196, 112)
ROUTE = (0.46, 0.22, 0.86, 1.0)
TRAIL = (0, 150, 136)
#: Route geometry: line width, arrowhead size (metres) and height above the floor.
_ROUTE_WIDTH, _ARROW_SIZE, _ROUTE_Z = 0.07, 0.24, 0.006
#: Smallest scale of the text (header, legend, caption) relative to a 480-pixel frame.
_MIN_TEXT_SCALE = 0.75
#: Smallest cells, in pixels, that get their id written on them, the letter S or D on the
#: start and destination, and an arrowhead on the route.
_MIN_LABELLED_CELL, _MIN_LETTERED_CELL, _MIN_ARROW_CELL = 26, 40, 20
#: Light from above and a little south-east: tops are lit almost fully (ambient + diffuse
#: close to 1, so the tile colours show as given), walls facing the camera a little less.
_LIGHT = {"lightDirection": [0.25, -0.5, 1.0], "lightAmbientCoeff": 0.62,
          "lightDiffuseCoeff": 0.42, "lightSpecularCoeff": 0.0}
#: Maps with more cells than this on a side get an inset framing the robot's neighbourhood,
#: ``INSET_HALF_SIZE`` metres around it, ``INSET_FRACTION`` of the view's width.
INSET_ABOVE, INSET_HALF_SIZE, INSET_FRACTION = 8, 1.2, 0.36
#: Trail points closer than this to the robot's centre are hidden under the robot.
_TRAIL_HIDDEN_RADIUS = 0.2


def rgb8(colour: Sequence[float]) -> tuple[int, int, int]:
    """8-bit RGB of a 0..1 RGBA colour."""
    return tuple(round(255 * channel) for channel in colour[:3])


@functools.lru_cache(maxsize=32)
def scaled_font(size: int) -> ImageFont.FreeTypeFont:
    """Pillow's bundled scalable font (Aileron) at ``size`` pixels.

    Raises:
        RuntimeError: when this Pillow cannot scale its font (older than 10.1, or built
            without FreeType), which would leave captions in an unreadable 11-pixel font.
    """
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1 has no size argument
        font = None
    if not isinstance(font, ImageFont.FreeTypeFont):
        import PIL

        raise RuntimeError(f"the GIF's text needs Pillow 10.1 or later with FreeType; found "
                           f"Pillow {PIL.__version__}: run 'pip install -U pillow', or pass "
                           "--no-gif")
    return font


def wrap_text(text: str, font: ImageFont.FreeTypeFont, width: float) -> list[str]:
    """Greedy word wrap: the lines of ``text`` each at most ``width`` pixels in ``font``.

    A single word wider than ``width`` gets a line of its own.
    """
    lines: list[str] = []
    for word in text.split():
        if lines and font.getlength(f"{lines[-1]} {word}") <= width:
            lines[-1] = f"{lines[-1]} {word}"
        else:
            lines.append(word)
    return lines


# -- the planned route as scene geometry ----------------------------------------------------
def route_mesh(scene: Scene, route_cells: Sequence[int], width: float = _ROUTE_WIDTH,
               arrow_size: float = _ARROW_SIZE) -> tuple[np.ndarray, np.ndarray]:
    """A flat polyline through the route's cell centres, with an arrowhead on every step.

    Each step from cell ``a`` to cell ``b`` is a quad ``width`` metres wide, extended by
    half its width at both ends (so corners close), plus a triangle of ``arrow_size``
    metres at its midpoint pointing from ``a`` to ``b`` (none when ``arrow_size`` is 0).
    Repeated cells are skipped. Returns ``(vertices, triangles)`` for
    ``navexplain.sim.scene.add_floor_mesh``.
    """
    centres = np.array([scene.cell_center(cell) for cell in route_cells], dtype=float)
    if len(centres):
        keep = np.ones(len(centres), dtype=bool)
        keep[1:] = np.any(np.diff(centres, axis=0) != 0, axis=1)
        centres = centres[keep]
    polygons = []
    for start, end in itertools.pairwise(centres):
        along = (end - start) / np.linalg.norm(end - start)
        across = np.array([-along[1], along[0]])  # along rotated +90 degrees
        half = width / 2
        first, last = start - along * half, end + along * half
        polygons.append([first - across * half, last - across * half,
                         last + across * half, first + across * half])
        if arrow_size <= 0:
            continue
        middle, size = (start + end) / 2, arrow_size
        polygons.append([middle - along * 0.4 * size - across * 0.5 * size,
                         middle + along * 0.6 * size,
                         middle - along * 0.4 * size + across * 0.5 * size])
    vertices, triangles = [], []
    for polygon in polygons:  # convex, counter-clockwise: a fan from the first corner
        base = len(vertices)
        vertices.extend([x, y, 0.0] for x, y in polygon)
        triangles.extend([base, base + k, base + k + 1] for k in range(1, len(polygon) - 1))
    return (np.array(vertices, dtype=float).reshape(-1, 3),
            np.array(triangles, dtype=np.int64).reshape(-1, 3))


# -- the renderer -----------------------------------------------------------------------------
class Renderer:
    """Renders frames of a scene with the planned route, for the execution GIF.

    Construction adds the route (visual-only, no collision) to the scene's client, frames
    the camera, renders the static scene once (to find which pixels show the floor, for the
    cell numbers) and draws the legend. Each ``capture`` then costs one
    ``getCameraImage`` plus a few cached pastes and the trail's polyline.

    Attributes:
        width, height: the frame's size in pixels.
        view_top, legend_top, caption_top: the first pixel row of the map view, the legend
            and the caption band (the header starts at row 0; the band ends the frame).
        camera: the map view's ``Camera`` (use ``camera.project`` to place things).
        route_bodies: the bodies of the route geometry added to the scene's client.

    Example (with a built ``scene``, its ``robot`` and the plan's nominal ``route``)::

        renderer = Renderer(scene, [cell for cell, _ in route], width=480)
        frame = renderer.capture(robot.pose()[:2], trail, "The robot moves east in grid 20.",
                                 "step 1 of 8")
        frame.shape  # (renderer.height, 480, 3), uint8
    """

    def __init__(self, scene: Scene, route_cells: Sequence[int], width: int = 480,
                 title: str | None = None):
        """Prepare the camera, the route geometry and the cached parts of every frame.

        Args:
            scene: the built scene (``navexplain.sim.scene.build_scene``); its client must be alive.
            route_cells: the planned (nominal) route's cells, start first.
            width: frame width in pixels (160 or more); the height follows the map's shape.
            title: the header's text; default ``"<map name> map"``.

        Raises:
            ValueError: when ``width`` is below 160 or a route cell is not on the map.
        """
        if width < 160:
            raise ValueError(f"frame width {width} is too small; expected 160 pixels or more")
        import pybullet

        self._pybullet = pybullet
        self.scene = scene
        self.camera = frame_camera(scene, width)
        # Widths in metres that stay visible (about 3 pixels) when a big map makes cells small.
        self._cell_pixels = cell_pixels(self.camera)
        route_width = max(_ROUTE_WIDTH, 3.0 / self._cell_pixels)
        arrow_size = _ARROW_SIZE if self._cell_pixels >= _MIN_ARROW_CELL else 0.0
        self.route_bodies = add_floor_mesh(
            scene.client, route_mesh(scene, route_cells, route_width, arrow_size), ROUTE,
            _ROUTE_Z)
        self.title = title if title is not None else f"{scene.grid_map.name or 'grid'} map"
        # Text shrinks with the frame but stays readable: at least 3/4 of its 480-pixel size.
        scale = max(width / 480, _MIN_TEXT_SCALE)
        self._header_font = scaled_font(round(15 * scale))
        self._legend_font = scaled_font(round(12 * scale))
        self._caption_size = round(16 * scale)
        self._header_height = round(30 * scale)
        self._legend = self._draw_legend(scale)
        self._caption_height = round(CAPTION_LINES * 1.3 * self._caption_size + 20 * scale)
        self._trail_width = max(2, round(3 * scale))
        self.view_top = self._header_height
        self.legend_top = self.view_top + self.camera.height
        self.caption_top = self.legend_top + self._legend.height
        self.height = self.caption_top + self._caption_height
        self.width = width
        self._overlay = self._draw_overlay()
        self._headers: dict[str, Image.Image] = {}
        self._captions: dict[str, Image.Image] = {}

    def remove_route(self) -> None:
        """Take the route geometry this renderer added out of the scene's client."""
        for body in self.route_bodies:
            self._pybullet.removeBody(body, physicsClientId=self.scene.client)
        self.route_bodies = ()

    # -- per frame ------------------------------------------------------------------------
    def render_view(self, segmentation: bool = False, camera: Camera | None = None,
                    ) -> tuple[np.ndarray, np.ndarray | None]:
        """The map view alone, straight from ``getCameraImage`` (the cost floor of a frame).

        Args:
            segmentation: also return the body id seen at each pixel.
            camera: another camera than the map view's (the inset's).

        Returns:
            ``(rgba (h, w, 4) uint8, segmentation (h, w) int32 body ids or None)``; the
            segmentation is -1 where no body is seen.
        """
        p, camera = self._pybullet, camera or self.camera
        flags = 0 if segmentation else p.ER_NO_SEGMENTATION_MASK
        _, _, rgba, _, mask = p.getCameraImage(
            camera.width, camera.height, camera.view_matrix, camera.projection_matrix,
            renderer=p.ER_TINY_RENDERER, shadow=0, flags=flags, physicsClientId=self.scene.client,
            **_LIGHT)
        # A PyBullet built without NumPy (e.g. from source) returns a tuple of ints: make
        # the dtype explicit so both kinds of build give the same uint8 image.
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)
        if not segmentation:
            return rgba, None
        return rgba, np.asarray(mask, dtype=np.int32).reshape(camera.height, camera.width)

    def _render_image(self) -> Image.Image:
        """The map view as a Pillow RGBA image sharing the rendered buffer."""
        rgba, _ = self.render_view()
        return Image.frombuffer("RGBA", (self.camera.width, self.camera.height),
                                np.ascontiguousarray(rgba), "raw", "RGBA", 0, 1)

    def capture(self, robot_xy: Sequence[float], trail: Sequence[Sequence[float]],
                caption: str, step_label: str, marks: RobotMarks | None = None) -> np.ndarray:
        """One frame: the scene as it is now, the trail, the caption and the step label.

        Args:
            robot_xy: the robot's ``(x, y)`` now; the trail's last stretch under it is hidden.
            trail: the robot's ``(x, y)`` positions so far (any length, oldest first).
            caption: the narration sentence of the current step.
            step_label: the header's right-hand text, e.g. ``"step 3 of 9"``.
            marks: the robot's pose and disturbances, drawn over the trail
                (``navexplain.sim.marks``); on a map larger than ``INSET_ABOVE`` cells a
                side, also in an inset that frames the robot's neighbourhood.

        Returns:
            ``(height, width, 3)`` uint8 RGB, read-only (copy it to draw on it).
        """
        frame = Image.new("RGB", (self.width, self.height))
        view = self._render_image().convert("RGB")
        for piece, position in self._overlay:
            view.paste(piece, position, piece)
        self._draw_trail(view, self.camera, robot_xy, trail)
        if marks is not None:
            draw_marks(view, self.camera, marks)
            if max(self.scene.grid_map.num_rows, self.scene.grid_map.num_cols) > INSET_ABOVE:
                self._draw_inset(view, robot_xy, trail, marks)
        frame.paste(self._header(step_label), (0, 0))
        frame.paste(view, (0, self.view_top))
        frame.paste(self._legend, (0, self.legend_top))
        frame.paste(self._caption(caption), (0, self.caption_top))
        return np.asarray(frame)

    def _draw_inset(self, view: Image.Image, robot_xy: Sequence[float],
                    trail: Sequence[Sequence[float]], marks: RobotMarks) -> None:
        """A zoomed view of the robot's neighbourhood in the view's top-right corner.

        ``INSET_HALF_SIZE`` metres around the robot on ``INSET_FRACTION`` of the view's
        width: the robot's 0.35 m come out at least ``MIN_ROBOT_PIXELS`` across.
        """
        size = max(96, round(view.width * INSET_FRACTION))
        camera = neighbourhood_camera(robot_xy[0], robot_xy[1], INSET_HALF_SIZE, size)
        inset = Image.fromarray(self.render_view(camera=camera)[0][:, :, :3])
        self._draw_trail(inset, camera, robot_xy, trail)
        draw_marks(inset, camera, marks)
        border = max(2, round(size / 60))
        framed = Image.new("RGB", (size + 2 * border, camera.height + 2 * border), INK)
        framed.paste(inset, (border, border))
        view.paste(framed, (view.width - framed.width - border, border))

    def _draw_trail(self, view: Image.Image, camera: Camera, robot_xy: Sequence[float],
                    trail: Sequence[Sequence[float]]) -> None:
        """The trail as a polyline in image space, stopping at the robot's edge."""
        points = np.asarray(trail, dtype=float).reshape(-1, 2)
        if len(points) < 2:
            return
        offsets = points - np.asarray(robot_xy[:2], dtype=float)
        near = np.hypot(offsets[:, 0], offsets[:, 1]) < _TRAIL_HIDDEN_RADIUS
        if near[-1]:  # hide the tail still under the robot, not earlier visits of its cell
            far = np.flatnonzero(~near)
            points = points[:far[-1] + 1] if far.size else points[:0]
        if len(points) < 2:
            return
        floor = np.concatenate([points, np.full((len(points), 1), _ROUTE_Z)], axis=1)
        pixels = camera.project(floor)
        ImageDraw.Draw(view).line([tuple(point) for point in pixels], fill=TRAIL,
                                  width=self._trail_width, joint="curve")

    # -- cached parts -----------------------------------------------------------------------
    def _header(self, step_label: str) -> Image.Image:
        """The header band: the title on the left, ``step_label`` on the right (cached)."""
        header = self._headers.get(step_label)
        if header is None:
            header = Image.new("RGB", (self.width, self._header_height), BAND)
            draw = ImageDraw.Draw(header)
            margin, middle = round(self._header_height * 0.4), self._header_height / 2
            draw.text((margin, middle), self.title, font=self._header_font, fill=BAND_TEXT,
                      anchor="lm")
            draw.text((self.width - margin, middle), step_label, font=self._header_font,
                      fill=ACCENT, anchor="rm")
            self._headers[step_label] = header
        return header

    def _caption(self, caption: str) -> Image.Image:
        """The caption band with ``caption`` wrapped to ``CAPTION_LINES`` lines (cached).

        A sentence too long for the lines at the normal size is set in a smaller font (down
        to 75 %), and cut with an ellipsis only if it still does not fit.
        """
        band = self._captions.get(caption)
        if band is not None:
            return band
        margin = round(self._caption_size * 0.9)
        usable = self.width - 2 * margin
        for size in range(self._caption_size, round(0.75 * self._caption_size) - 1, -1):
            font = scaled_font(size)
            lines = wrap_text(caption, font, usable)
            if len(lines) <= CAPTION_LINES:
                break
        if len(lines) > CAPTION_LINES:
            lines = lines[:CAPTION_LINES]
            while lines[-1] and font.getlength(lines[-1] + " …") > usable:
                lines[-1] = lines[-1].rsplit(" ", 1)[0] if " " in lines[-1] else ""
            lines[-1] = f"{lines[-1]} …".strip()
        band = Image.new("RGB", (self.width, self._caption_height), BAND)
        draw = ImageDraw.Draw(band)
        line_height = 1.3 * font.size
        top = (self._caption_height - line_height * len(lines)) / 2 + line_height / 2
        for number, line in enumerate(lines):
            draw.text((margin, top + number * line_height), line, font=font, fill=BAND_TEXT,
                      anchor="lm")
        self._captions[caption] = band
        return band

    def _draw_legend(self, scale: float) -> Image.Image:
        """The legend strip: a swatch and a word for each colour, flowed into rows."""
        font, swatch = self._legend_font, round(12 * scale)
        gap, pad, row_height = round(14 * scale), round(8 * scale), round(20 * scale)
        items = [("corridor", "corridor"), ("crowded", "crowded"),
                 ("endpoint", "start / destination"), ("landmark", "landmark"),
                 ("obstacle", "obstacle"), ("route", "planned route"), ("trail", "trail")]
        widths = [swatch + round(5 * scale) + font.getlength(text) for _, text in items]
        rows: list[list[int]] = [[]]
        used = pad
        for index, item_width in enumerate(widths):
            if rows[-1] and used + item_width > self.camera.width - pad:
                rows.append([])
                used = pad
            rows[-1].append(index)
            used += item_width + gap
        legend = Image.new("RGB", (self.camera.width, 2 * pad + row_height * len(rows)),
                           LEGEND_BACKGROUND)
        draw = ImageDraw.Draw(legend)
        for row_number, row in enumerate(rows):
            row_width = sum(widths[i] for i in row) + gap * (len(row) - 1)
            x = (self.camera.width - row_width) / 2
            middle = pad + row_height * (row_number + 0.5)
            for index in row:
                kind, text = items[index]
                box = (x, middle - swatch / 2, x + swatch, middle + swatch / 2)
                _draw_swatch(draw, kind, box, scale)
                draw.text((x + swatch + round(5 * scale), middle), text, font=font, fill=INK,
                          anchor="lm")
                x += widths[index] + gap
        return legend

    def _draw_overlay(self) -> list[tuple[Image.Image, tuple[int, int]]]:
        """The cell numbers, as RGBA pieces to paste on the map view, with their positions.

        The static scene is rendered once with its segmentation mask, and each cell number
        is kept only where its own floor (or obstacle top) is seen, so a box never carries
        a number of the floor behind it. The numbers are cut into one piece per band of
        rows, since pasting costs in proportion to the area pasted.
        """
        grid_map, camera = self.scene.grid_map, self.camera
        if self._cell_pixels < _MIN_LABELLED_CELL:
            return []
        _, segmentation = self.render_view(segmentation=True)
        labels = Image.new("RGBA", (camera.width, camera.height), (0, 0, 0, 0))
        owner = np.full((camera.height, camera.width), -2, dtype=np.int64)
        draw = ImageDraw.Draw(labels)
        font = scaled_font(int(min(14, max(9, round(self._cell_pixels * 0.16)))))
        for cell in range(grid_map.num_cells):
            self._draw_cell_label(draw, owner, font, cell)
        # The corridor is the bare floor: no body is seen there (-1).
        floor = np.fromiter((*self.scene.floor_bodies, -1), dtype=np.int64)
        seen = np.where(owner == -1, np.isin(segmentation, floor), owner == segmentation)
        overlay = np.asarray(labels).copy()
        overlay[~seen] = 0
        return _pieces(overlay)

    def _draw_cell_label(self, draw: ImageDraw.ImageDraw, owner: np.ndarray,
                         font: ImageFont.FreeTypeFont, cell: int) -> None:
        """Write ``cell``'s id in its north-west corner, and S or D in the north-east one.

        The letter is left out on cells under ``_MIN_LETTERED_CELL`` pixels, where the two
        would touch; the blue tile and the legend tell the start and destination apart.

        ``owner`` records, per pixel of the label's box, the body that must be seen there
        for the label to show: -1 for any floor body, else the obstacle's body id.
        """
        grid_map = self.scene.grid_map
        kind = grid_map.kind(cell)
        x, y = self.scene.cell_center(cell)
        obstacle = self.scene.obstacles.get(cell)
        z = OBSTACLE_HEIGHT if obstacle is not None else _ROUTE_Z
        inset = 0.5 - 0.08
        west, east = self.camera.project([[x - inset, y + inset, z], [x + inset, y + inset, z]])
        colour = _LABEL_COLOURS[kind]
        texts = [(west, str(cell), "la")]
        is_endpoint = kind in (CellKind.START, CellKind.DESTINATION)
        if is_endpoint and self._cell_pixels >= _MIN_LETTERED_CELL:
            texts.append((east, kind.symbol, "ra"))
        for anchor_point, text, anchor in texts:
            box = draw.textbbox(tuple(anchor_point), text, font=font, anchor=anchor)
            draw.text(tuple(anchor_point), text, font=font, fill=colour, anchor=anchor)
            left, top, right, bottom = (max(0, round(v)) for v in box)
            owner[top:bottom + 1, left:right + 1] = -1 if obstacle is None else obstacle


#: Colours of the cell numbers, by cell kind (RGBA): grey on white, pale on red and blue.
_LABEL_COLOURS = {
    CellKind.CORRIDOR: (128, 134, 146, 255),
    CellKind.LANDMARK: (128, 134, 146, 255),
    CellKind.CROWDED: (255, 222, 218, 255),
    CellKind.START: (222, 232, 255, 255),
    CellKind.DESTINATION: (222, 232, 255, 255),
    CellKind.OBSTACLE: (150, 152, 160, 255),
}


def _pieces(overlay: np.ndarray) -> list[tuple[Image.Image, tuple[int, int]]]:
    """An RGBA overlay cut into the bounding boxes of its bands of non-transparent rows."""
    rows = np.flatnonzero(overlay[:, :, 3].any(axis=1))
    pieces = []
    for band in np.split(rows, np.flatnonzero(np.diff(rows) > 1) + 1) if rows.size else []:
        top, bottom = int(band[0]), int(band[-1]) + 1
        columns = np.flatnonzero(overlay[top:bottom, :, 3].any(axis=0))
        left, right = int(columns[0]), int(columns[-1]) + 1
        piece = Image.fromarray(np.ascontiguousarray(overlay[top:bottom, left:right]), "RGBA")
        pieces.append((piece, (left, top)))
    return pieces


def _draw_swatch(draw: ImageDraw.ImageDraw, kind: str, box: tuple[float, ...],
                 scale: float) -> None:
    """One legend swatch in ``box``: a tile, a star, or a stroke for the route and trail."""
    left, top, right, bottom = box
    outline = (150, 154, 162)
    if kind in ("route", "trail"):
        colour = rgb8(ROUTE) if kind == "route" else TRAIL
        middle = (top + bottom) / 2
        draw.line([(left, middle), (right, middle)], fill=colour, width=max(2, round(3 * scale)))
        return
    if kind == "landmark":
        draw.rectangle(box, fill=rgb8(COLOURS["corridor"]), outline=outline)
        outline = star_outline((right - left) / 2)
        star = [((left + right) / 2 + x, (top + bottom) / 2 - y) for x, y in outline]
        draw.polygon(star, fill=rgb8(COLOURS["landmark"]))
        return
    draw.rectangle(box, fill=rgb8(COLOURS[kind]), outline=outline)
