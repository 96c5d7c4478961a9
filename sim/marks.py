"""Marks drawn over a frame's map view: the robot, its heading, and what disturbs it.

Everything is drawn in image space with Pillow after the scene is rendered, at world points
projected by the view's camera (``Camera.project``), so the marks line up with the scene:

    * the robot: a disc the size of its base (at least ``MIN_ROBOT_PIXELS`` across, so it
      stays visible on a big map) with a heading arrow from its centre past its front;
    * ``traction_loss``: a translucent blue tint on the floor around the robot (the slippery
      patch) and a spinning-wheel mark, an arc of arrows, at each wheel;
    * a push (``push_left``, ``push_right``, ``push_back``): a red arrow pointing at the
      robot from the side the shove comes from;
    * contact: a yellow flash ring around the robot while its bumper touches something.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from navexplain.sim.camera import Camera
from navexplain.sim.robot import BODY_RADIUS, TRACK
from PIL import Image, ImageDraw

__all__ = ["MIN_ROBOT_PIXELS", "RobotMarks", "draw_marks"]

#: The robot's disc is drawn at least this many pixels across.
MIN_ROBOT_PIXELS = 24
#: Colours, 8-bit RGBA.
_BODY, _OUTLINE, _HEADING = (242, 140, 26, 235), (60, 40, 20, 255), (25, 25, 25, 255)
_SLIPPERY, _SPIN = (70, 150, 255, 90), (20, 90, 220, 255)
_PUSH, _FLASH = (220, 30, 40, 255), (255, 214, 0, 255)
#: Radius of the slippery tint, in metres.
_SLIPPERY_RADIUS = 0.45


class RobotMarks(NamedTuple):
    """What to draw at the robot in one frame.

    Attributes:
        x, y, yaw: the robot's pose (metres, radians).
        active: the disturbances acting now (names as in ``navexplain.sim.disturbances``).
        push_direction: the world direction of a push acting now (radians), or None.
        contact: whether the bumper touches something now.
    """

    x: float
    y: float
    yaw: float
    active: tuple[str, ...] = ()
    push_direction: float | None = None
    contact: bool = False


def _pixels_per_metre(camera: Camera, x: float, y: float) -> float:
    """The image scale at a floor point: pixels per metre, measured across 1 m."""
    ends = camera.project([[x - 0.5, y, 0.0], [x + 0.5, y, 0.0]])
    return float(abs(ends[1, 0] - ends[0, 0]))


def draw_marks(view: Image.Image, camera: Camera, marks: RobotMarks) -> None:
    """Draw the robot and its disturbances' marks on ``view`` (an RGB map view, in place)."""
    layer = Image.new("RGBA", view.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    (cx, cy), = camera.project([[marks.x, marks.y, 0.07]])
    scale = _pixels_per_metre(camera, marks.x, marks.y)
    radius = max(BODY_RADIUS * scale, MIN_ROBOT_PIXELS / 2)
    grow = radius / (BODY_RADIUS * scale) if scale else 1.0  # marks grow with the disc
    if "traction_loss" in marks.active:
        tint = _SLIPPERY_RADIUS * scale * grow
        draw.ellipse([cx - tint, cy - tint, cx + tint, cy + tint], fill=_SLIPPERY)
    draw.ellipse([cx - radius, cy - radius, cx + radius, cy + radius], fill=_BODY,
                 outline=_OUTLINE, width=max(1, round(radius / 8)))
    heading = _image_direction(camera, marks, marks.yaw)
    _arrow(draw, (cx, cy), (cx + 1.25 * radius * heading[0], cy + 1.25 * radius * heading[1]),
           _HEADING, max(2, round(radius / 5)))
    if "traction_loss" in marks.active:
        side = (-heading[1], heading[0])
        for sign in (1, -1):  # beside each wheel, just outside the disc
            reach = max(TRACK / 2 * scale * grow, radius) * 1.25
            wheel = (cx + sign * side[0] * reach, cy + sign * side[1] * reach)
            _spin(draw, wheel, max(5.0, radius / 2.2))
    if marks.push_direction is not None:
        towards = _image_direction(camera, marks, marks.push_direction)
        tip = (cx - towards[0] * radius * 1.05, cy - towards[1] * radius * 1.05)
        tail = (tip[0] - towards[0] * radius * 2.2, tip[1] - towards[1] * radius * 2.2)
        _arrow(draw, tail, tip, _PUSH, max(3, round(radius / 3.5)))
    if marks.contact:
        ring = radius * 1.45
        draw.ellipse([cx - ring, cy - ring, cx + ring, cy + ring], outline=_FLASH,
                     width=max(2, round(radius / 4)))
        for index in range(8):
            angle = index * math.pi / 4
            inner, outer = ring * 1.1, ring * 1.45
            draw.line([(cx + inner * math.cos(angle), cy + inner * math.sin(angle)),
                       (cx + outer * math.cos(angle), cy + outer * math.sin(angle))],
                      fill=_FLASH, width=max(2, round(radius / 6)))
    view.paste(layer, (0, 0), layer)


def _image_direction(camera: Camera, marks: RobotMarks, angle: float) -> tuple[float, float]:
    """The unit image-space direction of a world direction ``angle`` at the robot."""
    ends = camera.project([[marks.x, marks.y, 0.07],
                           [marks.x + 0.1 * math.cos(angle), marks.y + 0.1 * math.sin(angle),
                            0.07]])
    delta = ends[1] - ends[0]
    length = float(np.hypot(*delta)) or 1.0
    return float(delta[0] / length), float(delta[1] / length)


def _arrow(draw: ImageDraw.ImageDraw, tail: Sequence[float], tip: Sequence[float],
           colour: tuple[int, ...], width: int) -> None:
    """A straight arrow from ``tail`` to ``tip`` with a filled head."""
    dx, dy = tip[0] - tail[0], tip[1] - tail[1]
    length = math.hypot(dx, dy) or 1.0
    ux, uy = dx / length, dy / length
    head = max(3.0 * width, 6.0)
    base = (tip[0] - ux * head, tip[1] - uy * head)
    draw.line([tuple(tail), base], fill=colour, width=width)
    draw.polygon([tuple(tip), (base[0] - uy * head * 0.6, base[1] + ux * head * 0.6),
                  (base[0] + uy * head * 0.6, base[1] - ux * head * 0.6)], fill=colour)


def _spin(draw: ImageDraw.ImageDraw, centre: Sequence[float], radius: float) -> None:
    """A spinning-wheel mark: a three-quarter circle ending in an arrowhead."""
    x, y = centre
    draw.arc([x - radius, y - radius, x + radius, y + radius], 0, 270, fill=_SPIN,
             width=max(2, round(radius / 3)))
    size = radius * 0.7
    draw.polygon([(x + radius, y - size * 0.2), (x + radius - size, y + size * 0.4),
                  (x + radius + size, y + size * 0.4)], fill=_SPIN)
