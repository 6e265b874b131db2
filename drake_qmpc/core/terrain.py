"""Terrain as data: slopes, stairs, rough ground and free boxes, as one set of boxes.

Point contact needs convex geometry, so every terrain feature is made of boxes
(:class:`Box`): a slope is a tilted box (and a plateau), a flight of stairs a box per step,
rough ground a tile per cell of a height field. The same boxes are built into the plant
(:func:`drake_qmpc.robots.environment.AddGround`), drawn in the replay, and answer the
controller's and the plots' questions through :class:`TerrainMap`: the ground's height and
normal under a point (the top face of the highest box there, else the flat ground at z = 0).

The features' parameters (:class:`Slope`, :class:`Stairs`, :class:`Rough`) are the scenario's
``terrain`` section's; every length is in metres and every angle in degrees.
"""


import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_qmpc.core.jit import njit

#: Thickness of a slope's box and depth of a box under the ground [m].
_SLAB = 0.1


@dataclass(frozen=True)
class Box:
    """A box of the terrain: its centre (3,) [m], rotation R_WBox (3, 3) and full size
    (3,) [m]; its top face (+z of the box) is the walking surface."""

    center: tuple[float, float, float]
    rotation: tuple[tuple[float, float, float], ...]
    size: tuple[float, float, float]
    name: str = "box"


@dataclass
class Slope:
    """A ramp of ``angle`` along ``heading`` (0: +x) starting ``start`` from the origin,
    ``length`` long (along the slope's run) and ``width`` wide; then a plateau of
    ``plateau``; then, if ``down``, a ramp back to the ground of the same length."""

    angle: float = 15.0
    heading: float = 0.0
    start: float = 1.0
    length: float = 2.0
    plateau: float = 1.0
    down: bool = True
    width: float = 3.0

    def validate(self) -> None:
        if not 0.0 < self.angle <= 40.0:
            raise ValueError(f"angle must be in (0, 40] deg, got {self.angle}")
        for name in ("length", "width"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0 m, got {getattr(self, name)}")
        if not self.plateau >= 0.0:
            raise ValueError(f"plateau must be >= 0 m, got {self.plateau}")
        for name in ("heading", "start"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)}")


@dataclass
class Stairs:
    """A flight of ``count`` steps of ``rise`` and ``run`` along ``heading`` from ``start``,
    ``width`` wide; then, if ``down``, a landing of ``landing`` and the same steps down."""

    rise: float = 0.08
    run: float = 0.25
    count: int = 5
    heading: float = 0.0
    start: float = 1.0
    width: float = 2.0
    down: bool = True
    landing: float = 1.0

    def validate(self) -> None:
        if not 0.0 < self.rise <= 0.3:
            raise ValueError(f"rise must be in (0, 0.3] m, got {self.rise}")
        for name in ("run", "width"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0 m, got {getattr(self, name)}")
        if not (isinstance(self.count, int) and 1 <= self.count <= 100):
            raise ValueError(f"count must be an integer in [1, 100], got {self.count}")
        if not self.landing >= 0.0:
            raise ValueError(f"landing must be >= 0 m, got {self.landing}")


@dataclass
class Rough:
    """Rough ground over the rectangle ``area`` [x_min, x_max, y_min, y_max]: square tiles
    of ``tile`` whose tops are a height field, from ``seed`` (uniform noise smoothed over
    ``correlation`` tiles, scaled to +-``amplitude``) or from ``file`` (a ``.npy`` array of
    heights [m], or a grayscale PNG scaled to +-``amplitude``), resampled onto the tiles.
    The field's mean is the surrounding ground's height (0). Building the plant costs time
    growing with the square of the tiles (500: ~1 s; 2000: ~14 s), simulating it hardly
    any."""

    amplitude: float = 0.03
    tile: float = 0.2
    area: list[float] = field(default_factory=lambda: [1.0, 11.0, -1.0, 1.0])
    seed: int = 0
    correlation: float = 2.0
    file: str = ""

    def validate(self) -> None:
        if not 0.0 <= self.amplitude <= 0.2:
            raise ValueError(f"amplitude must be in [0, 0.2] m, got {self.amplitude}")
        if not 0.02 <= self.tile <= 1.0:
            raise ValueError(f"tile must be in [0.02, 1] m, got {self.tile}")
        a = self.area
        if len(a) != 4 or not all(map(math.isfinite, a)) or a[1] <= a[0] or a[3] <= a[2]:
            raise ValueError(f"area must be [x_min, x_max, y_min, y_max] with min < max, got {a}")
        n = math.ceil((a[1] - a[0]) / self.tile) * math.ceil((a[3] - a[2]) / self.tile)
        if n > 4000:
            # Drake registers each box in time growing with the boxes so far: 500 tiles
            # build in ~1 s, 2000 in ~14 s, 4000 in about a minute.
            raise ValueError(f"area / tile gives {n} tiles (at most 4000: building the plant "
                             f"takes time growing with their square): a larger tile or a "
                             f"smaller area")
        if not self.correlation >= 0.0:
            raise ValueError(f"correlation must be >= 0 tiles, got {self.correlation}")
        if self.file:
            if Path(self.file).suffix.lower() not in (".npy", ".png"):
                raise ValueError(f"file must be a .npy or .png height map, got {self.file!r}")
            _read_height_map(Path(self.file), self.amplitude)  # readable, a 2-D field


def _rz(heading_deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(heading_deg)), math.sin(math.radians(heading_deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _ry(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _box(center, R, size, name) -> Box:
    return Box(tuple(map(float, center)), tuple(tuple(map(float, r)) for r in np.asarray(R)),
               tuple(map(float, size)), name)


def _along(heading: float, s: float, z: float) -> np.ndarray:
    """The point ``s`` along ``heading`` from the origin, at height ``z``."""
    return _rz(heading) @ np.array([s, 0.0, z])


def slope_boxes(slope: Slope, index: int = 0) -> list[Box]:
    """The ramp up (a tilted slab whose top face rises from z = 0 at ``start``), the
    plateau and the ramp down."""
    a = math.radians(slope.angle)
    run = slope.length
    rise = run * math.tan(a)
    surface = run / math.cos(a)  # the ramp's top face along its fall line
    Rz = _rz(slope.heading)
    boxes = []
    for k, (s0, sign) in enumerate([(slope.start, 1.0)] + (
            [(slope.start + run + slope.plateau, -1.0)] if slope.down else [])):
        R = Rz @ _ry(-sign * a)  # pitched so that +x of the box climbs (up) or falls (down)
        # The top face's centre, then the slab's centre half a thickness below it.
        top = _along(slope.heading, s0 + 0.5 * run, 0.5 * rise)
        center = top - R[:, 2] * (0.5 * _SLAB)
        boxes.append(_box(center, R, (surface, slope.width, _SLAB), f"slope{index}_ramp{k}"))
    if slope.plateau > 0:
        center = _along(slope.heading, slope.start + run + 0.5 * slope.plateau,
                        0.5 * (rise - _SLAB))
        boxes.append(_box(center, Rz, (slope.plateau, slope.width, rise + _SLAB),
                          f"slope{index}_plateau"))
    return boxes


def stairs_boxes(stairs: Stairs, index: int = 0) -> list[Box]:
    """A box per step, each from under the ground to its tread (a solid flight), and the
    landing and the steps down."""
    Rz = _rz(stairs.heading)
    boxes = []
    treads = [(stairs.start + i * stairs.run, stairs.run, (i + 1) * stairs.rise)
              for i in range(stairs.count)]
    top = stairs.count * stairs.rise
    after = stairs.start + stairs.count * stairs.run
    if stairs.down:
        treads.append((after, stairs.landing, top)) if stairs.landing > 0 else None
        after += stairs.landing
        treads += [(after + i * stairs.run, stairs.run, top - (i + 1) * stairs.rise)
                   for i in range(stairs.count - 1)]
    for i, (s0, run, h) in enumerate(treads):
        center = _along(stairs.heading, s0 + 0.5 * run, 0.5 * (h - _SLAB))
        boxes.append(_box(center, Rz, (run, stairs.width, h + _SLAB), f"stairs{index}_{i}"))
    return boxes


def rough_heights(rough: Rough) -> np.ndarray:
    """The tiles' heights (n_x, n_y) [m], mean 0."""
    x0, x1, y0, y1 = rough.area
    nx, ny = math.ceil((x1 - x0) / rough.tile), math.ceil((y1 - y0) / rough.tile)
    if rough.file:
        field_ = _read_height_map(Path(rough.file), rough.amplitude)
        ix = np.linspace(0, field_.shape[0] - 1, nx).round().astype(int)
        iy = np.linspace(0, field_.shape[1] - 1, ny).round().astype(int)
        h = field_[np.ix_(ix, iy)]
        return h - h.mean()
    rng = np.random.default_rng(rough.seed)
    h = rng.uniform(-1.0, 1.0, (nx, ny))
    width = int(round(rough.correlation))
    if width > 0:  # a moving average over (2 w + 1)^2 tiles, wrapped at the edges
        k = np.ones(2 * width + 1) / (2 * width + 1)
        h = np.apply_along_axis(lambda r: np.convolve(np.pad(r, width, mode="wrap"), k,
                                                      "valid"), 0, h)
        h = np.apply_along_axis(lambda r: np.convolve(np.pad(r, width, mode="wrap"), k,
                                                      "valid"), 1, h)
    h = h - h.mean()
    peak = np.abs(h).max()
    return h * (rough.amplitude / peak) if peak > 0 else h


def _read_height_map(path: Path, amplitude: float) -> np.ndarray:
    if not path.is_file():
        raise ValueError(f"file: no such height map {str(path)!r}")
    if path.suffix.lower() == ".npy":
        h = np.load(path)
        if h.ndim != 2 or not np.all(np.isfinite(h)):
            raise ValueError(f"file: {path} must hold a 2-D array of finite heights [m]")
        return np.asarray(h, dtype=float)
    from matplotlib.image import imread  # the PNG reader matplotlib already has

    img = np.asarray(imread(str(path)), dtype=float)
    if img.ndim == 3:
        img = img[..., :3].mean(axis=-1)
    span = img.max() - img.min()
    g = (img - img.min()) / span if span > 0 else np.zeros_like(img)
    # Image rows run down the picture (-y), columns along +x: as (x, y).
    return (2.0 * g - 1.0)[::-1].T * amplitude


def rough_boxes(rough: Rough, index: int = 0) -> list[Box]:
    """A tile per cell, from under the lowest tile to its height."""
    h = rough_heights(rough)
    x0, _, y0, _ = rough.area
    bottom = -rough.amplitude - _SLAB
    boxes = []
    eye = np.eye(3)
    for i in range(h.shape[0]):
        for j in range(h.shape[1]):
            top = h[i, j]
            center = (x0 + (i + 0.5) * rough.tile, y0 + (j + 0.5) * rough.tile,
                      0.5 * (top + bottom))
            boxes.append(_box(center, eye, (rough.tile, rough.tile, top - bottom),
                              f"rough{index}_{i}_{j}"))
    return boxes


#: The cell of the map's grid of candidate boxes [m].
_CELL = 0.25


class TerrainMap:
    """The ground's height and normal under a point: the highest top face of the boxes that
    cover it, else the flat ground (``ground``, normal +z).

    A grid of ``_CELL`` cells lists the boxes whose top face reaches into each cell, so a
    query looks at a few boxes whatever the terrain's size (a compiled kernel:
    :func:`_query_kernel`; the 500 Hz loop asks it for the four feet).

    Args:
        boxes: the terrain's boxes (:func:`layout`).
        ground: the flat ground's height outside the boxes [m].
    """

    def __init__(self, boxes: list[Box], ground: float = 0.0):
        self._ground = float(ground)
        n = len(boxes)
        R = np.array([b.rotation for b in boxes], dtype=float).reshape(n, 3, 3)
        half = 0.5 * np.array([b.size for b in boxes], dtype=float).reshape(n, 3)
        c = np.array([b.center for b in boxes], dtype=float).reshape(n, 3)
        normal = R[:, :, 2].copy()  # the top faces' normals (world)
        top = c + normal * half[:, 2:3]  # the top faces' centres
        self._flat = n == 0
        # Per box: [top (3), normal (3), R^T rows (9), half x, half y].
        self._boxes = np.hstack([top, normal, np.transpose(R, (0, 2, 1)).reshape(n, 9),
                                 half[:, :2]]) if n else np.zeros((0, 17))
        # The top faces' xy extents (their four corners), binned into the grid.
        corners = np.array([[sx, sy] for sx in (-1, 1) for sy in (-1, 1)], dtype=float)
        if n:
            xy = top[:, None, :2] + np.einsum("bij,bkj->bki", R[:, :2, :2],
                                              corners * half[:, None, :2])
            lo, hi = xy.min(axis=1), xy.max(axis=1)
            self._origin = lo.min(axis=0)
            shape = np.ceil((hi.max(axis=0) - self._origin) / _CELL).astype(int) + 1
            self._shape = (int(shape[0]), int(shape[1]))
            cells: list[list[int]] = [[] for _ in range(self._shape[0] * self._shape[1])]
            for b in range(n):
                i0, j0 = ((lo[b] - self._origin) // _CELL).astype(int)
                i1, j1 = ((hi[b] - self._origin) // _CELL).astype(int)
                for i in range(i0, i1 + 1):
                    for j in range(j0, j1 + 1):
                        cells[i * self._shape[1] + j].append(b)
            self._start = np.cumsum([0] + [len(x) for x in cells]).astype(np.int64)
            self._index = np.array([b for x in cells for b in x], dtype=np.int64)
        else:
            self._origin, self._shape = np.zeros(2), (0, 0)
            self._start, self._index = np.zeros(1, np.int64), np.zeros(0, np.int64)

    @property
    def is_flat(self) -> bool:
        return self._flat

    def query(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Heights (...,) [m] and unit normals (..., 3) under the points (x, y)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        shape = x.shape
        out = np.empty((x.size, 4))
        _query_kernel(np.ascontiguousarray(x.reshape(-1)), np.ascontiguousarray(y.reshape(-1)),
                      self._ground, self._boxes, self._origin, self._shape[0], self._shape[1],
                      _CELL, self._start, self._index, out)
        return out[:, 0].reshape(shape), out[:, 1:].reshape(shape + (3,))

    def height(self, x, y) -> np.ndarray:
        """The ground's height [m] under (x, y) (arrays broadcast)."""
        return self.query(x, y)[0]


def _query_kernel(x, y, ground, boxes, origin, nx, ny, cell, start, index, out) -> None:
    """:meth:`TerrainMap.query` into ``out`` (n, 4) = [height, normal]."""
    for p in range(x.shape[0]):
        best, k_best = ground, -1
        i = int(math.floor((x[p] - origin[0]) / cell))
        j = int(math.floor((y[p] - origin[1]) / cell))
        if 0 <= i < nx and 0 <= j < ny:
            c = i * ny + j
            for m in range(start[c], start[c + 1]):
                b = boxes[index[m]]
                if b[5] <= 1e-6:  # a top face standing on edge covers nothing
                    continue
                dx, dy = x[p] - b[0], y[p] - b[1]
                z = b[2] - (b[3] * dx + b[4] * dy) / b[5]
                dz = z - b[2]
                lx = b[6] * dx + b[7] * dy + b[8] * dz  # R^T (p - top)
                ly = b[9] * dx + b[10] * dy + b[11] * dz
                if abs(lx) <= b[15] + 1e-12 and abs(ly) <= b[16] + 1e-12 and z > best:
                    best, k_best = z, index[m]
        out[p, 0] = best
        if k_best >= 0:
            out[p, 1], out[p, 2], out[p, 3] = boxes[k_best, 3], boxes[k_best, 4], boxes[k_best, 5]
        else:
            out[p, 1], out[p, 2], out[p, 3] = 0.0, 0.0, 1.0


_query_kernel = njit(_query_kernel)


#: How far the flat ground around rough ground reaches [m].
_FAR = 50.0


@dataclass(frozen=True)
class TerrainLayout:
    """The terrain as built: its boxes and the height of the plant's ground half space
    (0, unless rough ground reaches below it: then the half space is lowered under the
    lowest tile and the flat ground around the rough area is four slabs)."""

    boxes: tuple[Box, ...]
    half_space_z: float = 0.0

    def map(self) -> TerrainMap:
        return TerrainMap(list(self.boxes), ground=self.half_space_z)


def layout(slopes=(), stairs=(), rough=(), extra=()) -> TerrainLayout:
    """Every feature's boxes (in this order: ``extra``, slopes, stairs, rough ground) and
    the ground half space's height."""
    boxes = list(extra)
    for i, s in enumerate(slopes):
        boxes += slope_boxes(s, i)
    for i, s in enumerate(stairs):
        boxes += stairs_boxes(s, i)
    z = 0.0
    for i, r in enumerate(rough):
        boxes += rough_boxes(r, i)
        x0, x1, y0, y1 = r.area
        z = min(z, -r.amplitude - 2 * _SLAB)
        eye = np.eye(3)
        # The flat ground (top at 0) around the area: west, east, south, north slabs.
        for name, (cx, cy, sx, sy) in {
                "w": (0.5 * (x0 - _FAR), 0.0, _FAR + x0, 2 * _FAR),
                "e": (0.5 * (x1 + _FAR), 0.0, _FAR - x1, 2 * _FAR),
                "s": (0.5 * (x0 + x1), 0.5 * (y0 - _FAR), x1 - x0, _FAR + y0),
                "n": (0.5 * (x0 + x1), 0.5 * (y1 + _FAR), x1 - x0, _FAR - y1)}.items():
            if sx > 0 and sy > 0:
                boxes.append(_box((cx, cy, -0.5 * _SLAB), eye, (sx, sy, _SLAB),
                                  f"rough{i}_ground_{name}"))
    return TerrainLayout(tuple(boxes), z)
