"""The map view's camera: framing a scene from a tilted viewpoint, and projecting points.

The camera sits south of the map, tilted ``TILT_DEGREES`` off vertical and looking north
(so north is up in the image, as in the map file), and frames the map, its border wall and
the obstacles' tops whole. Its matrices are OpenGL's, column-major, as
``pybullet.getCameraImage`` takes them; ``Camera.project`` maps world points to pixels with
the same matrices, so overlays drawn in image space line up with the rendered scene.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from navexplain.sim.scene import CELL_SIZE, OBSTACLE_HEIGHT, WALL_HEIGHT, WALL_THICKNESS, Scene

__all__ = ["FIELD_OF_VIEW_DEGREES", "MAX_VIEW_ASPECT", "MIN_VIEW_ASPECT", "TILT_DEGREES",
           "Camera", "cell_pixels", "frame_camera", "neighbourhood_camera"]

#: Camera tilt off vertical and its vertical field of view, in degrees.
TILT_DEGREES = 16.0
FIELD_OF_VIEW_DEGREES = 28.0
#: The map view's height is kept between these multiples of its width.
MIN_VIEW_ASPECT, MAX_VIEW_ASPECT = 0.45, 1.25


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: image size and OpenGL matrices (column-major, as PyBullet takes).

    Attributes:
        width: image width in pixels.
        height: image height in pixels.
        view_matrix: world -> eye transform, 16 floats, column-major.
        projection_matrix: eye -> clip transform, 16 floats, column-major.
    """

    width: int
    height: int
    view_matrix: tuple[float, ...]
    projection_matrix: tuple[float, ...]

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel ``(column, row)`` coordinates of world points ``(N, 3)``, rows from the top.

        ``clip = P V [x y z 1]``; ``ndc = clip[:3] / clip[3]``; column ``(ndc_x + 1) w / 2``,
        row ``(1 - ndc_y) h / 2``.
        """
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        homogeneous = np.concatenate([points, np.ones((len(points), 1))], axis=1)
        transform = (np.reshape(self.projection_matrix, (4, 4)).T
                     @ np.reshape(self.view_matrix, (4, 4)).T)
        clip = homogeneous @ transform.T
        ndc = clip[:, :2] / clip[:, 3:4]
        return np.stack([(ndc[:, 0] + 1) * self.width / 2,
                         (1 - ndc[:, 1]) * self.height / 2], axis=1)


def _map_box(scene: Scene) -> np.ndarray:
    """The 8 corners of the box holding the map, its wall and the obstacles' tops."""
    width, height = scene.size
    top = max(OBSTACLE_HEIGHT, WALL_HEIGHT)
    return np.array([[x, y, z] for x in (-WALL_THICKNESS, width + WALL_THICKNESS)
                     for y in (-WALL_THICKNESS, height + WALL_THICKNESS) for z in (0.0, top)])


def _look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """The row-major view matrix of a camera at ``eye`` looking at ``target`` (gluLookAt)."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    side = np.cross(forward, up)
    side /= np.linalg.norm(side)
    true_up = np.cross(side, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = side, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def _perspective(fov_degrees: float, near: float, far: float) -> np.ndarray:
    """The row-major perspective projection of a square image (gluPerspective)."""
    focal = 1.0 / math.tan(math.radians(fov_degrees) / 2)
    return np.array([[focal, 0, 0, 0], [0, focal, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
                     [0, 0, -1, 0]])


def frame_camera(scene: Scene, width: int, tilt_degrees: float = TILT_DEGREES,
                 fov_degrees: float = FIELD_OF_VIEW_DEGREES) -> Camera:
    """A camera south of the map, tilted ``tilt_degrees`` off vertical, framing it whole.

    The map, its border wall and the obstacles' tops are projected with a square
    perspective; the image height follows the projected box's aspect (clamped to
    ``[MIN_VIEW_ASPECT, MAX_VIEW_ASPECT]`` times ``width``), and an off-centre scale of the
    projection fits the box to the image with a 3 % margin.
    """
    return _frame_box(_map_box(scene), width, (MIN_VIEW_ASPECT, MAX_VIEW_ASPECT),
                      tilt_degrees, fov_degrees)


def neighbourhood_camera(x: float, y: float, half_size: float, width: int,
                         tilt_degrees: float = TILT_DEGREES,
                         fov_degrees: float = FIELD_OF_VIEW_DEGREES) -> Camera:
    """A square camera framing the floor within ``half_size`` metres of ``(x, y)``.

    The same tilt as the map view, so an inset made with it looks like a zoom of the map.
    """
    box = np.array([[x + dx, y + dy, z] for dx in (-half_size, half_size)
                    for dy in (-half_size, half_size) for z in (0.0, 0.1)])
    return _frame_box(box, width, (1.0, 1.0), tilt_degrees, fov_degrees)


def _frame_box(corners: np.ndarray, width: int, aspects: tuple[float, float],
               tilt_degrees: float, fov_degrees: float) -> Camera:
    """A camera south of a box, tilted off vertical, fitting the box's corners to the image."""
    low_xy, high_xy = corners[:, :2].min(axis=0), corners[:, :2].max(axis=0)
    target = np.array([*(low_xy + high_xy) / 2, 0.0])
    radius = 0.5 * math.hypot(*(high_xy - low_xy))
    distance = 1.15 * radius / math.tan(math.radians(fov_degrees) / 2)
    tilt = math.radians(tilt_degrees)
    eye = target + distance * np.array([0.0, -math.sin(tilt), math.cos(tilt)])
    view = _look_at(eye, target, np.array([0.0, math.cos(tilt), math.sin(tilt)]))
    near, far = max(0.1, distance - 2 * radius), distance + 2 * radius
    projection = _perspective(fov_degrees, near, far)
    clip = np.concatenate([corners, np.ones((len(corners), 1))], axis=1) @ (
        projection @ view).T
    ndc = clip[:, :2] / clip[:, 3:4]
    low, high = ndc.min(axis=0), ndc.max(axis=0)
    extent = (high - low) * 1.06
    aspect = min(max(extent[1] / extent[0], aspects[0]), aspects[1])
    height = 2 * round(width * aspect / 2)
    # Uniform pixels: widen whichever extent is short of the image's aspect.
    extent = np.maximum(extent, [extent[1] * width / height, extent[0] * height / width])
    centre = (low + high) / 2
    fit = np.eye(4)
    fit[0, 0], fit[1, 1] = 2 / extent[0], 2 / extent[1]
    fit[0, 3], fit[1, 3] = -2 * centre[0] / extent[0], -2 * centre[1] / extent[1]
    # Rows x_clip' = s (x_clip - c w_clip) keep the matrix projective: ndc' = s (ndc - c).
    return Camera(int(width), int(height), tuple(view.T.ravel()),
                  tuple((fit @ projection).T.ravel()))


def cell_pixels(camera: Camera) -> float:
    """The width in pixels of a cell at the map's south edge (the nearest, largest row)."""
    corner = camera.project([[0, 0, 0], [CELL_SIZE, 0, 0]])
    return float(abs(corner[1, 0] - corner[0, 0]))
