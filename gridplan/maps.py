"""Floor maps: the frozen `GridMap` and `load_map` for ROS YAML, bare images and Moving AI grids.

Conventions (docs/ARCHITECTURE.md): `free[r, c]` True = free, row 0 = top of the image,
cell `(r, c)` has its centre at world `x = ox + (c + 0.5) * res`, `y = oy + (H - r - 0.5) * res`
where `(ox, oy, yaw)` is the world pose of the lower-left pixel (ROS convention; the yaw is
stored but, as in most ROS consumers, not applied).

>>> import numpy as np
>>> grid = GridMap.from_array(np.ones((2, 3), bool), resolution_m=0.5)
>>> grid.cell_to_world((1, 0)).tolist()
[0.25, 0.25]
>>> grid.world_to_cell((1.4, 0.9)).tolist()
[0, 2]
"""
from __future__ import annotations

import dataclasses
import importlib.resources
import logging
import math
from numbers import Real
from pathlib import Path

import cv2
import numpy as np
import yaml

from gridplan.errors import MapError, ParamError

log = logging.getLogger(__name__)

DEFAULT_RESOLUTION_M = 0.05
"""Metres per pixel of a bare image when none is given (the common value of ROS maps)."""
DEFAULT_FREE_THRESHOLD = 250
"""Grey level (0-255) from which a pixel of a bare image is free."""
ROS_MODES = ("trinary", "scale", "raw")
ROS_REQUIRED_KEYS = ("image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate")
MOVINGAI_PASSABLE = b".G"


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class GridMap:
    """A validated occupancy grid; arrays are read-only copies.

    free: bool (H, W), True = free. resolution_m: metres per cell. origin: (x, y, yaw) of the
    lower-left pixel. source: where it came from (a path or "array"). unknown: optional bool
    (H, W) of cells the file marks unknown (never free); None when the format has no unknown.
    """

    free: np.ndarray
    resolution_m: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = "array"
    unknown: np.ndarray | None = None

    def __post_init__(self):
        free = _read_only_bool(self.free, "free", self.source)
        if free.ndim != 2:
            raise MapError(f"{self.source}: map must be 2-D, got shape {free.shape}")
        if free.size < 2:
            raise MapError(f"{self.source}: map has {free.size} cell(s); at least 2 are needed")
        if not free.any():
            unknown = "" if self.unknown is None else f" ({int(np.count_nonzero(self.unknown))} unknown)"
            raise MapError(
                f"{self.source}: no free cell in the {free.shape[0]}x{free.shape[1]} map{unknown}; "
                "check negate, the thresholds or free_threshold"
            )
        object.__setattr__(self, "free", free)
        object.__setattr__(self, "resolution_m", _positive_number(self.resolution_m, "resolution", self.source))
        object.__setattr__(self, "origin", _origin(self.origin, self.source))
        object.__setattr__(self, "source", str(self.source))
        if self.unknown is not None:
            unknown = _read_only_bool(self.unknown, "unknown", self.source)
            if unknown.shape != free.shape or (unknown & free).any():
                raise MapError(f"{self.source}: unknown must have the map's shape and hold no free cell")
            object.__setattr__(self, "unknown", unknown)

    @classmethod
    def from_array(cls, free, *, resolution_m=DEFAULT_RESOLUTION_M, origin=(0.0, 0.0, 0.0), source="array"):
        """A map from a 2-D array of bools (or 0/1): `GridMap.from_array(np.ones((3, 4), bool))`."""
        return cls(free=free, resolution_m=resolution_m, origin=origin, source=source)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) in cells."""
        return self.free.shape

    @property
    def n_free(self) -> int:
        return int(np.count_nonzero(self.free))

    def cell_to_world(self, rc) -> np.ndarray:
        """World (x, y) in metres of cell centres; `rc` is (2,) or (N, 2) as (row, col)."""
        rc = np.asarray(rc, dtype=np.float64)
        x = self.origin[0] + (rc[..., 1] + 0.5) * self.resolution_m
        y = self.origin[1] + (self.shape[0] - rc[..., 0] - 0.5) * self.resolution_m
        return np.stack([x, y], axis=-1)

    def world_to_cell(self, xy) -> np.ndarray:
        """Integer (row, col) of the cells holding world points `xy` ((2,) or (N, 2), metres).

        Points outside the map give indices outside `[0, H) x [0, W)`; see `contains`.
        """
        xy = np.asarray(xy, dtype=np.float64)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution_m)
        row = np.floor(self.shape[0] - (xy[..., 1] - self.origin[1]) / self.resolution_m)
        return np.stack([row, col], axis=-1).astype(np.int64)

    def contains(self, rc) -> np.ndarray:
        """True where integer cells `rc` ((2,) or (N, 2)) lie inside the map."""
        rc = np.asarray(rc)
        return (rc[..., 0] >= 0) & (rc[..., 0] < self.shape[0]) & (rc[..., 1] >= 0) & (rc[..., 1] < self.shape[1])

    def __repr__(self):
        h, w = self.shape
        return (
            f"GridMap({self.source!r}, {h}x{w} cells, {self.resolution_m:g} m/cell, "
            f"{w * self.resolution_m:.1f} x {h * self.resolution_m:.1f} m, {self.n_free} free)"
        )


def default_map_path() -> Path:
    """Path of the project's default map (`A.yaml`, shipped in the package `gridplan.data`)."""
    return Path(str(importlib.resources.files("gridplan.data").joinpath("A.yaml")))


def load_map(path, *, resolution_m=None, free_threshold=None, origin=None) -> GridMap:
    """Load a map file into a `GridMap`; the format follows the suffix.

    - `.yaml`/`.yml`: ROS map_server YAML and its image (modes trinary, scale, raw; negate).
    - `.map`: Moving AI grid, `.` and `G` passable, 1 unit per cell unless `resolution_m`.
    - anything else: an image (PNG, PGM, BMP, ...), free = grey >= `free_threshold` (default
      250) and opaque; `resolution_m` default 0.05.
    `resolution_m` and `origin` (x, y[, yaw]) given here override what a file says.
    `free_threshold` (grey level 0-255) applies to bare images only.
    A bad file raises `MapError` naming it; a bad keyword value raises `ParamError`.

    >>> load_map("no/such/map.yaml")
    Traceback (most recent call last):
    gridplan.errors.MapError: no/such/map.yaml: no such file
    """
    path = Path(path)
    try:
        overrides = {
            "resolution_m": None if resolution_m is None else _positive_number(resolution_m, "resolution_m", path),
            "origin": None if origin is None else _origin(origin, path),
        }
    except MapError as exc:
        raise ParamError(str(exc)) from None
    suffix = path.suffix.lower()
    if free_threshold is not None and suffix in (".yaml", ".yml", ".map"):
        raise ParamError(f"free_threshold={free_threshold!r} applies to bare images only, not to {path}")
    _check_file(path)
    if suffix in (".yaml", ".yml"):
        grid = _load_ros_yaml(path)
    elif suffix == ".map":
        grid = _load_movingai(path)
    else:
        threshold = DEFAULT_FREE_THRESHOLD if free_threshold is None else free_threshold
        grid = _load_bare_image(path, _free_threshold(threshold))
    overrides = {key: value for key, value in overrides.items() if value is not None}
    if overrides:
        grid = dataclasses.replace(grid, **overrides)
    log.info("loaded %r", grid)
    return grid


def save_map(grid: GridMap, yaml_path) -> Path:
    """Write `grid` as a ROS map: a PNG (255 free, 205 unknown, 0 occupied) beside a trinary YAML.

    The PNG takes the YAML's name with `.png`; a map without unknown cells is a 1-bit PNG.
    Returns the YAML path; `load_map` reads it back to the same cells.
    """
    yaml_path = Path(yaml_path)
    png_path = yaml_path.with_suffix(".png")
    pixels = np.where(grid.free, 255, 0).astype(np.uint8)
    has_unknown = grid.unknown is not None and grid.unknown.any()
    if has_unknown:
        pixels[grid.unknown] = 205
    params = [cv2.IMWRITE_PNG_COMPRESSION, 9] + ([] if has_unknown else [cv2.IMWRITE_PNG_BILEVEL, 1])
    ok, encoded = cv2.imencode(".png", pixels, params)
    if not ok:
        raise MapError(f"{png_path}: could not encode the map as PNG")
    meta = {
        "image": png_path.name,
        "mode": "trinary",
        "resolution": grid.resolution_m,
        "origin": list(grid.origin),
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    png_path.write_bytes(encoded.tobytes())
    yaml_path.write_text(yaml.safe_dump(meta, sort_keys=False, default_flow_style=None))
    return yaml_path


# --- formats -------------------------------------------------------------------------------


def _load_bare_image(path: Path, free_threshold: float) -> GridMap:
    grey, alpha, max_value = _grey_and_alpha(_read_image(path), include_alpha=False)
    free = grey * (255.0 / max_value) >= free_threshold
    if alpha is not None:
        free &= alpha == max_value
    return GridMap(free=free, resolution_m=DEFAULT_RESOLUTION_M, source=str(path))


def _load_movingai(path: Path) -> GridMap:
    lines = _read_text(path).splitlines()
    header = [line.split() for line in lines[:4]]
    try:
        ok = header[0][0] == "type" and header[3] == ["map"]
        height = int(header[1][1]) if header[1][0] == "height" else -1
        width = int(header[2][1]) if header[2][0] == "width" else -1
    except (IndexError, ValueError):
        ok = False
    if not ok or height < 0 or width < 0:
        raise MapError(f"{path}: not a Moving AI map (expected 'type', 'height H', 'width W', 'map' lines)")
    rows = [line.rstrip("\r\n") for line in lines[4 : 4 + height]]
    if len(rows) < height:
        raise MapError(f"{path}: header says height {height} but there are {len(rows)} rows")
    bad = next((i for i, row in enumerate(rows) if len(row) != width), None)
    if bad is not None:
        raise MapError(f"{path}: row {bad} has {len(rows[bad])} characters, header says width {width}")
    if height * width == 0:
        raise MapError(f"{path}: map has {height * width} cells")
    chars = np.frombuffer("".join(rows).encode("ascii", "replace"), dtype=np.uint8).reshape(height, width)
    free = np.isin(chars, np.frombuffer(MOVINGAI_PASSABLE, dtype=np.uint8))
    return GridMap(free=free, resolution_m=1.0, source=str(path))


@dataclasses.dataclass(frozen=True, eq=False)
class RosRaster:
    """A map_server YAML read and checked, with its decoded image (``read_ros_yaml``); also
    the reader of Nav2 costmap filter masks (``gridplan.zones``)."""

    image: np.ndarray
    mode: str
    negate: bool
    free_thresh: float
    occupied_thresh: float
    resolution_m: float
    origin: tuple[float, float, float]


def read_ros_yaml(path) -> RosRaster:
    """The checked keys of a map_server YAML and its decoded image; MapError names the file.

    >>> read_ros_yaml("no/such/mask.yaml")
    Traceback (most recent call last):
    gridplan.errors.MapError: no/such/mask.yaml: no such file
    """
    path = Path(path)
    _check_file(path)
    try:
        meta = yaml.safe_load(_read_text(path))
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        line = f" at line {where.line + 1}" if where is not None else ""
        raise MapError(f"{path}: not valid YAML{line}") from None
    if not isinstance(meta, dict):
        raise MapError(f"{path}: a ROS map YAML must be a mapping of keys, got {type(meta).__name__}")
    missing = [key for key in ROS_REQUIRED_KEYS if key not in meta]
    if missing:
        raise MapError(f"{path}: missing required key(s) {', '.join(missing)}")
    mode = meta.get("mode", "trinary")
    if mode not in ROS_MODES:
        raise MapError(f"{path}: unknown mode {mode!r} (expected one of {', '.join(ROS_MODES)})")
    resolution_m = _positive_number(meta["resolution"], "resolution", path)
    free_thresh = _probability(meta["free_thresh"], "free_thresh", path)
    occupied_thresh = _probability(meta["occupied_thresh"], "occupied_thresh", path)
    if free_thresh > occupied_thresh:
        raise MapError(f"{path}: free_thresh {free_thresh} is above occupied_thresh {occupied_thresh}")
    negate = meta["negate"]
    if negate not in (0, 1):  # True/False compare equal to 1/0
        raise MapError(f"{path}: negate must be 0 or 1, got {negate!r}")
    if not isinstance(meta["image"], str) or not meta["image"]:
        raise MapError(f"{path}: image must be a file name, got {meta['image']!r}")
    image_path = path.parent / meta["image"]
    _check_file(image_path, context=f"{path}: image ")
    origin = _origin(meta["origin"], path)
    if origin[2] != 0.0:
        log.warning("%s: %s", path, yaw_warning(origin[2]))
    return RosRaster(_read_image(image_path), mode, bool(negate), free_thresh, occupied_thresh, resolution_m, origin)


def _load_ros_yaml(path: Path) -> GridMap:
    ros = read_ros_yaml(path)
    free, unknown = _ros_classify(ros.image, ros.mode, ros.negate, ros.free_thresh, ros.occupied_thresh)
    return GridMap(
        free=free,
        resolution_m=ros.resolution_m,
        origin=ros.origin,
        source=str(path),
        unknown=unknown,
    )


def ros_occupancy(ros: RosRaster) -> np.ndarray:
    """Each pixel's occupancy in [0, 1] as map_server reads it (float64 (h, w)), NaN where the
    format itself says unknown: trinary and scale ``(max - grey) / max`` (``grey / max`` with
    negate; trinary averages the alpha channel in, scale calls a non-opaque pixel unknown),
    raw the value / 100 (above 100 unknown, negate ignored, as in Nav2)."""
    grey, alpha, max_value = _grey_and_alpha(ros.image, include_alpha=(ros.mode == "trinary"))
    if ros.mode == "raw":
        percent = np.rint(grey * (255.0 / max_value))
        return np.where(percent > 100, np.nan, percent / 100.0)
    occupancy = grey / max_value if ros.negate else (max_value - grey) / max_value
    if ros.mode == "scale" and alpha is not None:
        occupancy = np.where(alpha == max_value, occupancy, np.nan)
    return occupancy
def yaw_warning(yaw_rad: float) -> str:
    """What a map origin's yaw != 0 means here (said by the loader, the plan and ``info``)."""
    return (f"origin yaw {yaw_rad:g} rad is stored but not applied: the plan stays axis-aligned in the "
            f"image, and map_server notes that much of the navigation stack ignores the yaw too; check "
            f"that the robot's map agrees")


def _ros_classify(image, mode, negate, free_thresh, occupied_thresh):
    """(free, unknown) of an image read the way map_server / Nav2 map_io read it.

    trinary: grey = mean of all channels, alpha included; p = (max - grey) / max (negate:
    grey / max); free p < free_thresh, occupied p > occupied_thresh, unknown between.
    scale: alpha excluded from the mean; a non-opaque pixel is unknown; between the
    thresholds the cell is graded (neither free nor unknown). raw (Nav2): the grey value,
    ignoring negate, is an occupancy percentage 0-100, anything above is unknown; for
    planning a value below 100 * free_thresh is free.
    """
    grey, alpha, max_value = _grey_and_alpha(image, include_alpha=(mode == "trinary"))
    if mode == "raw":
        percent = np.rint(grey * (255.0 / max_value))
        unknown = percent > 100
        return (percent < 100.0 * free_thresh) & ~unknown, unknown
    occupancy = grey / max_value if negate else (max_value - grey) / max_value
    free = occupancy < free_thresh
    if mode == "trinary":
        return free, ~free & ~(occupancy > occupied_thresh)
    if alpha is None:
        return free, np.zeros_like(free)
    opaque = alpha == max_value
    return free & opaque, ~opaque


# --- reading and validation helpers -------------------------------------------------------


def _check_file(path: Path, context: str = "") -> None:
    """Raise MapError unless `path` is a non-empty file; `context` prefixes the message."""
    problem = None
    if not path.exists():
        problem = "no such file"
    elif path.is_dir():
        problem = "is a directory"
    elif path.stat().st_size == 0:
        problem = "is empty (0 bytes)"
    if problem:
        raise MapError(f"{context}{path}: {problem}")


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise MapError(f"{path}: cannot read as text ({exc.__class__.__name__})") from None


def _read_image(path: Path) -> np.ndarray:
    """Decode any image OpenCV reads, keeping channels, alpha and bit depth."""
    try:
        data = np.fromfile(path, dtype=np.uint8)
    except OSError as exc:
        raise MapError(f"{path}: cannot read ({exc.strerror})") from None
    image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED)
    if image is None or image.size == 0:
        raise MapError(f"{path}: not a readable image (unknown format, truncated or corrupt)")
    if image.dtype not in (np.uint8, np.uint16):
        raise MapError(f"{path}: unsupported pixel type {image.dtype} (8- or 16-bit images only)")
    if image.shape[0] * image.shape[1] < 2:
        raise MapError(f"{path}: image has {image.shape[0] * image.shape[1]} pixel(s); at least 2 are needed")
    return image


def _grey_and_alpha(image: np.ndarray, include_alpha: bool):
    """(mean of channels as float64, alpha channel or None, full-scale value 255 or 65535).

    The alpha channel is averaged in when `include_alpha` (map_server's trinary mode).
    """
    max_value = 65535.0 if image.dtype == np.uint16 else 255.0
    if image.ndim == 2:
        return image.astype(np.float64), None, max_value
    has_alpha = image.shape[2] in (2, 4)
    alpha = image[..., -1] if has_alpha else None
    colour = image if include_alpha or not has_alpha else image[..., :-1]
    return colour.mean(axis=2, dtype=np.float64), alpha, max_value


def _read_only_bool(array, name, source) -> np.ndarray:
    array = np.asarray(array)
    if array.dtype != bool:
        if not np.isin(array, (0, 1)).all():
            raise MapError(f"{source}: {name} must be an array of bools or 0/1, got dtype {array.dtype}")
    out = np.array(array, dtype=bool, copy=True)
    out.setflags(write=False)
    return out


def _number(value, name, source) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise MapError(f"{source}: {name} must be a finite number, got {value!r}")
    return float(value)


def _positive_number(value, name, source) -> float:
    value_f = _number(value, name, source)
    if value_f <= 0:
        raise MapError(f"{source}: {name} must be > 0, got {value!r}")
    return value_f


def _probability(value, name, source) -> float:
    value_f = _number(value, name, source)
    if not 0.0 <= value_f <= 1.0:
        raise MapError(f"{source}: {name} must be in [0, 1], got {value!r}")
    return value_f


def _origin(value, source) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) not in (2, 3):
        raise MapError(f"{source}: origin must be [x, y] or [x, y, yaw], got {value!r}")
    numbers = tuple(_number(v, "origin", source) for v in value)
    return numbers if len(numbers) == 3 else (*numbers, 0.0)


def _free_threshold(value) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not 0 < value <= 255:
        raise ParamError(f"free_threshold must be a grey level in (0, 255], got {value!r}")
    return float(value)
