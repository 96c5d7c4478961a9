"""The PyBullet scene built from a grid map: floor, coloured tiles, obstacles, border wall.

Coordinate convention (used by every module of ``sim``; 1 m cells):
    The map lies in the positive quadrant of the world's x-y plane, z up, the floor at
    z = 0. Cell ``(row, col)`` is the square ``[col, col + 1] x [num_rows - row - 1,
    num_rows - row]``; its centre is ``x = col + 0.5``, ``y = num_rows - row - 0.5``.
    So east (col + 1) is +x and north (row - 1) is +y, as in the map file, where north is
    up. ``cell_center`` and ``cell_at`` convert between cell ids and world points.

Heading convention:
    A yaw of 0 faces east (+x) and yaw grows counter-clockwise: pi/2 faces north, pi west,
    -pi/2 south (``action_heading``).

Scene contents (the paper's Figure 2 colours):
    * one static collision plane for the floor, not drawn: the corridor's white is the
      bare floor, since the CPU renderer clears its image to white (``COLOURS["corridor"]``
      is that white). Drawing a white tile on every corridor cell would look the same and
      cost about 40 % of each frame: the renderer's cost is per shaded pixel;
    * visual-only floor tiles, merged into one mesh per colour so that a 50x50 map is a
      handful of bodies: red crowded passage, blue start and destination; a yellow star on
      each landmark (a white cell); thin grey grid lines between the cells;
    * obstacles as near-black 1 m boxes with collision shapes (the robot bumps into them);
    * a border wall around the map, with collision shapes.

Everything is created with an explicit ``physicsClientId``; the caller owns the client
(``p.connect(p.DIRECT)``) and disconnects it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from navexplain.planning import Action, CellKind, GridMap

__all__ = [
    "CELL_SIZE",
    "COLOURS",
    "FLOOR_LATERAL_FRICTION",
    "FLOOR_ROLLING_FRICTION",
    "FLOOR_SPINNING_FRICTION",
    "GRID_LINE_PER_CELL",
    "GRID_LINE_WIDTH",
    "OBSTACLE_HEIGHT",
    "OBSTACLE_LATERAL_FRICTION",
    "WALL_HEIGHT",
    "WALL_THICKNESS",
    "Scene",
    "action_heading",
    "add_floor_mesh",
    "build_scene",
    "cell_at",
    "cell_center",
    "star_outline",
]

#: Side of a cell, in metres.
CELL_SIZE = 1.0
#: Coulomb friction of the floor: rubber wheels on a hard floor (mu about 1).
FLOOR_LATERAL_FRICTION = 1.0
#: Rolling and spinning friction of the floor: none, so that wheels roll freely.
FLOOR_ROLLING_FRICTION = 0.0
FLOOR_SPINNING_FRICTION = 0.0
#: Friction of obstacles and walls: low, so that a bumping robot slides along them.
OBSTACLE_LATERAL_FRICTION = 0.3
#: Height of an obstacle box, in metres.
OBSTACLE_HEIGHT = 0.5
#: Height and thickness of the border wall (outside the map's square), in metres.
WALL_HEIGHT = 0.3
WALL_THICKNESS = 0.1
#: Width of the grid lines drawn between cells, in metres: at least this, and at least
#: ``GRID_LINE_PER_CELL`` per cell of the map's longer side, so that a line stays about one
#: pixel wide in a 480-pixel view of a big map (a thinner one breaks up into dashes).
GRID_LINE_WIDTH = 0.025
GRID_LINE_PER_CELL = 0.0025
#: Heights above the floor of the visual-only layers: tiles, grid lines, landmark stars.
_TILE_Z = 0.002
_GRID_Z = 0.004
_STAR_Z = 0.004
#: Outer and inner radius of a landmark star, as fractions of a cell.
_STAR_OUTER, _STAR_INNER = 0.36, 0.15
#: Triangles per mesh piece: at most 3 vertices each keeps a piece under PyBullet's limit.
_MAX_MESH_TRIANGLES = 30_000

#: RGBA colours of the scene, by what they show; the renderer's legend uses the same ones.
#: The corridor is the white the renderer clears to (no tile is drawn for it).
COLOURS: Mapping[str, tuple[float, float, float, float]] = MappingProxyType({
    "corridor": (1.0, 1.0, 1.0, 1.0),
    "crowded": (0.85, 0.16, 0.15, 1.0),
    "endpoint": (0.16, 0.38, 0.86, 1.0),
    "landmark": (1.0, 0.84, 0.12, 1.0),
    "obstacle": (0.10, 0.10, 0.12, 1.0),
    "wall": (0.30, 0.31, 0.34, 1.0),
    "grid": (0.62, 0.64, 0.68, 1.0),
})
#: The colour of the tile drawn on each kind of cell; corridor and landmark cells have none.
_TILE_COLOUR = {
    CellKind.CROWDED: "crowded",
    CellKind.START: "endpoint",
    CellKind.DESTINATION: "endpoint",
}


def cell_center(grid_map: GridMap, cell: int) -> tuple[float, float]:
    """The world ``(x, y)`` of a cell's centre: ``(col + 0.5, num_rows - row - 0.5)``.

    Raises:
        ValueError: when ``cell`` is not a cell id of ``grid_map``.
    """
    if not grid_map.contains(cell):
        raise ValueError(f"cell {cell} is not on the {grid_map.num_rows}x{grid_map.num_cols} "
                         f"map; expected 0 to {grid_map.num_cells - 1}")
    row, col = grid_map.row_col(cell)
    return (col + 0.5) * CELL_SIZE, (grid_map.num_rows - row - 0.5) * CELL_SIZE


def cell_at(grid_map: GridMap, x: float, y: float) -> int | None:
    """The id of the cell containing the world point ``(x, y)``, or None off the map.

    The inverse of ``cell_center``: ``col = floor(x)``, ``row = num_rows - 1 - floor(y)``.
    """
    col = math.floor(x / CELL_SIZE)
    row = grid_map.num_rows - 1 - math.floor(y / CELL_SIZE)
    if 0 <= row < grid_map.num_rows and 0 <= col < grid_map.num_cols:
        return grid_map.cell(row, col)
    return None


def action_heading(action: Action) -> float:
    """The yaw, in radians, of a move's direction: east 0, north pi/2, west pi, south -pi/2.

    Raises:
        ValueError: for ``Action.STOP``, which has no direction.
    """
    if action is Action.STOP:
        raise ValueError("stop has no heading; expected north, south, east or west")
    row_change, col_change = action.delta
    return math.atan2(-row_change, col_change)


@dataclass(frozen=True, eq=False)
class Scene:
    """The bodies of a built scene, in one PyBullet client.

    Attributes:
        client: the PyBullet physics client id the bodies live in.
        grid_map: the map the scene was built from.
        floor: body id of the floor (a collision plane at z = 0, not drawn).
        tiles: colour name (a key of ``COLOURS``) -> body ids of its merged tile mesh (one
            body up to 100x100 cells; larger maps split a mesh into pieces).
        grid: body ids of the merged grid lines.
        stars: body ids of the merged landmark stars (empty when the map has none).
        obstacles: obstacle cell id -> body id of its box.
        walls: body ids of the four border walls (north, south, east, west).
    """

    client: int
    grid_map: GridMap
    floor: int
    tiles: Mapping[str, tuple[int, ...]]
    grid: tuple[int, ...]
    stars: tuple[int, ...]
    obstacles: Mapping[int, int]
    walls: tuple[int, int, int, int]

    @property
    def size(self) -> tuple[float, float]:
        """The map's ``(width, height)`` in metres: x extent, y extent."""
        return self.grid_map.num_cols * CELL_SIZE, self.grid_map.num_rows * CELL_SIZE

    def cell_center(self, cell: int) -> tuple[float, float]:
        """The world ``(x, y)`` of a cell's centre (see the module's convention)."""
        return cell_center(self.grid_map, cell)

    def cell_at(self, x: float, y: float) -> int | None:
        """The cell containing ``(x, y)``, or None off the map."""
        return cell_at(self.grid_map, x, y)

    @property
    def body_ids(self) -> tuple[int, ...]:
        """Every body of the scene, in creation order."""
        tiles = tuple(body for bodies in self.tiles.values() for body in bodies)
        return (self.floor, *tiles, *self.grid, *self.stars, *self.obstacles.values(),
                *self.walls)

    @property
    def floor_bodies(self) -> frozenset[int]:
        """The bodies drawn at floor level: tiles, grid lines and stars."""
        tiles = (body for bodies in self.tiles.values() for body in bodies)
        return frozenset((*tiles, *self.grid, *self.stars))


def build_scene(client: int, grid_map: GridMap) -> Scene:
    """Create the scene of ``grid_map`` in the PyBullet client ``client``.

    The client is expected to be fresh or to hold only the robot; gravity and the time step
    are the caller's. A 50x50 map takes about 0.1 s, nearly all of it one body per obstacle
    (they share one box shape); the tiles of one colour are a single mesh.
    """
    import pybullet as p

    width, height = grid_map.num_cols * CELL_SIZE, grid_map.num_rows * CELL_SIZE
    floor = _create_floor(p, client)
    tiles = {}
    for colour in dict.fromkeys(_TILE_COLOUR.values()):
        kinds = [kind for kind, name in _TILE_COLOUR.items() if name == colour]
        cells = np.flatnonzero(np.isin(grid_map.kinds.ravel(), kinds))
        if cells.size:
            tiles[colour] = add_floor_mesh(
                client, _tile_mesh(grid_map, cells), COLOURS[colour], _TILE_Z)
    grid = add_floor_mesh(client, _grid_mesh(grid_map), COLOURS["grid"], _GRID_Z)
    landmarks = grid_map.landmarks
    stars = (add_floor_mesh(client, _star_mesh(grid_map, landmarks), COLOURS["landmark"],
                            _STAR_Z) if landmarks else ())
    obstacle_cells = grid_map.cells_of_kind(CellKind.OBSTACLE)
    obstacles = dict(zip(obstacle_cells, _create_obstacles(p, client, grid_map, obstacle_cells),
                         strict=True))
    walls = _create_walls(p, client, width, height)
    return Scene(client, grid_map, floor, MappingProxyType(tiles), grid, stars,
                 MappingProxyType(obstacles), walls)


# -- bodies ---------------------------------------------------------------------------------
def _create_floor(p, client: int) -> int:
    """A static collision plane at z = 0, not drawn (the renderer's white shows through)."""
    collision = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=client)
    # A body without a visual is drawn from its collision shape (here an endless plane,
    # the costliest shape to render), so the floor gets a 1 cm cube hidden under the map.
    hidden = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.005] * 3,
                                 visualFramePosition=[0.5, 0.5, -0.1], physicsClientId=client)
    floor = p.createMultiBody(0, collision, hidden, [0, 0, 0], physicsClientId=client)
    p.changeDynamics(floor, -1, lateralFriction=FLOOR_LATERAL_FRICTION,
                     rollingFriction=FLOOR_ROLLING_FRICTION,
                     spinningFriction=FLOOR_SPINNING_FRICTION, restitution=0.0,
                     physicsClientId=client)
    return floor


def add_floor_mesh(client: int, mesh: tuple[np.ndarray, np.ndarray],
                   colour: Sequence[float], z: float) -> tuple[int, ...]:
    """Static visual-only bodies showing a flat, upward-facing triangle mesh at height ``z``.

    ``mesh`` is ``(vertices (N, 3), triangles (M, 3) of vertex indices)``, counter-clockwise
    seen from above; ``colour`` is RGBA in 0..1. Nothing collides with these bodies.

    The mesh is split into pieces of at most ``_MAX_MESH_TRIANGLES`` triangles (so at most
    90 000 vertices), PyBullet's limit per shape being a little above 100 000 vertices; a
    100x100 map needs one piece per layer.
    """
    import pybullet as p

    vertices, indices = mesh
    bodies = []
    for first in range(0, len(indices), _MAX_MESH_TRIANGLES):
        triangles = indices[first:first + _MAX_MESH_TRIANGLES]
        used = np.unique(triangles)
        renumber = np.zeros(len(vertices), dtype=np.int64)
        renumber[used] = np.arange(used.size)
        piece = vertices[used]
        # Explicit upward normals: without them the mesh is lit by the ambient term alone.
        normals = np.zeros_like(piece)
        normals[:, 2] = 1.0
        visual = p.createVisualShape(p.GEOM_MESH, vertices=piece.tolist(),
                                     indices=renumber[triangles].ravel().tolist(),
                                     normals=normals.tolist(), rgbaColor=colour,
                                     physicsClientId=client)
        bodies.append(p.createMultiBody(0, -1, visual, [0, 0, z], physicsClientId=client))
    return tuple(bodies)


def _tile_mesh(grid_map: GridMap, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two upward-facing triangles per cell, covering the whole cell."""
    rows, cols = np.divmod(cells, grid_map.num_cols)
    half = CELL_SIZE / 2
    centre_x = (cols + 0.5) * CELL_SIZE
    centre_y = (grid_map.num_rows - rows - 0.5) * CELL_SIZE
    return _rectangles_mesh(np.stack([centre_x - half, centre_y - half,
                                      centre_x + half, centre_y + half], axis=1))


def _grid_mesh(grid_map: GridMap) -> tuple[np.ndarray, np.ndarray]:
    """Thin quads along every cell border, one per cell edge.

    One quad per edge rather than per line: the CPU renderer scans each triangle's
    bounding box, which for a long line slanted by the perspective would be large.
    """
    rows, cols = grid_map.num_rows, grid_map.num_cols
    half = max(GRID_LINE_WIDTH, GRID_LINE_PER_CELL * max(rows, cols)) / 2
    # (x0, y0, x1, y1) of each edge: vertical edges then horizontal ones.
    xs, ys = np.meshgrid(np.arange(cols + 1), np.arange(rows), indexing="ij")
    vertical = np.stack([xs - half, ys, xs + half, ys + 1], axis=-1).reshape(-1, 4)
    xs, ys = np.meshgrid(np.arange(cols), np.arange(rows + 1), indexing="ij")
    horizontal = np.stack([xs, ys - half, xs + 1, ys + half], axis=-1).reshape(-1, 4)
    return _rectangles_mesh(np.concatenate([vertical, horizontal]) * CELL_SIZE)


def _rectangles_mesh(rectangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two upward-facing triangles per axis-aligned rectangle ``(x0, y0, x1, y1)``."""
    x0, y0, x1, y1 = rectangles.T
    vertices = np.zeros((len(rectangles), 4, 3))
    vertices[:, :, 0] = np.stack([x0, x1, x1, x0], axis=1)
    vertices[:, :, 1] = np.stack([y0, y0, y1, y1], axis=1)
    first = 4 * np.arange(len(rectangles))[:, None]
    indices = first + np.array([0, 1, 2, 0, 2, 3])  # counter-clockwise seen from above
    return vertices.reshape(-1, 3), indices


def star_outline(radius: float) -> np.ndarray:
    """The ten ``(x, y)`` corners of the landmark star of outer ``radius``, around (0, 0).

    Counter-clockwise with y up, the first point facing north; inner corners at
    ``_STAR_INNER / _STAR_OUTER`` of the radius.
    """
    angles = math.pi / 2 + np.arange(10) * math.pi / 5
    radii = np.where(np.arange(10) % 2 == 0, 1.0, _STAR_INNER / _STAR_OUTER) * radius
    return np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)


def _star_mesh(grid_map: GridMap, cells: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """A flat five-pointed star on each cell: a fan of ten triangles around its centre."""
    outline = star_outline(_STAR_OUTER * CELL_SIZE)
    vertices, indices = [], []
    for number, cell in enumerate(cells):
        x, y = cell_center(grid_map, cell)
        points = np.zeros((11, 3))
        points[0, :2] = x, y
        points[1:, 0] = x + outline[:, 0]
        points[1:, 1] = y + outline[:, 1]
        vertices.append(points)
        base = 11 * number
        spokes = np.arange(10)
        indices.append(np.stack([np.full(10, base), base + 1 + spokes,
                                 base + 1 + (spokes + 1) % 10], axis=1))
    return np.concatenate(vertices), np.concatenate(indices)


def _create_obstacles(p, client: int, grid_map: GridMap, cells: tuple[int, ...]) -> list[int]:
    """One static 1 m box per obstacle cell, sharing one collision and one visual shape."""
    if not cells:
        return []
    half = [CELL_SIZE / 2, CELL_SIZE / 2, OBSTACLE_HEIGHT / 2]
    collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=COLOURS["obstacle"],
                                 physicsClientId=client)
    # One call per box: PyBullet's batchPositions form leaves getNumBodies() stale.
    bodies = [p.createMultiBody(0, collision, visual,
                                [*cell_center(grid_map, cell), OBSTACLE_HEIGHT / 2],
                                physicsClientId=client) for cell in cells]
    for body in bodies:
        p.changeDynamics(body, -1, lateralFriction=OBSTACLE_LATERAL_FRICTION, restitution=0.0,
                         physicsClientId=client)
    return bodies


def _create_walls(p, client: int, width: float, height: float) -> tuple[int, int, int, int]:
    """Four static walls just outside the map's square: north, south, east, west."""
    thickness = WALL_THICKNESS
    long_x = [width / 2 + thickness, thickness / 2, WALL_HEIGHT / 2]
    long_y = [thickness / 2, height / 2 + thickness, WALL_HEIGHT / 2]
    placements = (
        (long_x, [width / 2, height + thickness / 2]),
        (long_x, [width / 2, -thickness / 2]),
        (long_y, [width + thickness / 2, height / 2]),
        (long_y, [-thickness / 2, height / 2]),
    )
    walls = []
    for half, (x, y) in placements:
        collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=COLOURS["wall"],
                                     physicsClientId=client)
        wall = p.createMultiBody(0, collision, visual, [x, y, WALL_HEIGHT / 2],
                                 physicsClientId=client)
        p.changeDynamics(wall, -1, lateralFriction=OBSTACLE_LATERAL_FRICTION, restitution=0.0,
                         physicsClientId=client)
        walls.append(wall)
    return tuple(walls)
