"""
Worlds as maps: an occupancy grid read as nav2_map_server reads a map YAML and its image.

A map YAML has ``image``, ``resolution`` [m/cell], ``origin`` [x, y, yaw] (the pose of the image's
bottom-left pixel), ``negate``, ``occupied_thresh``, ``free_thresh`` and ``mode`` (trinary, scale
or raw; default trinary). The cells follow map_server (Jazzy 1.3.13, map_io.cpp): a pixel's gray
g in 0..255 gives p = g / 255 (float32), occupancy occ = p with negate, else 1 - p; trinary:
occ >= occupied_thresh is 100, occ <= free_thresh 0, else -1; scale: the values between are
round(100 (occ - free) / (occupied - free)); with an alpha channel, a pixel not opaque is -1
(trinary and scale); raw: g itself when 0..100, else -1. Rows are stored bottom first, as in
nav_msgs/OccupancyGrid.

What stops a beam or a robot: cells of 100 (trinary, scale), or of at least
100 * occupied_thresh (raw; 65 for a grid taken from a topic). Unknown cells (-1) let both
through, as the loopback simulator's beams do.

Files are read by functions the caller passes (``read_text``, ``read_yaml`` and ``read_image``):
this module opens nothing and needs numpy only. Numbers are read as map_server's yaml-cpp reads
them (``as<double>``: decimal and exponent forms, quoted or not; ``.inf`` and ``.nan``), then
judged. A map holds at most ``MAX_CELLS`` cells. Failures raise ``MapError`` with the LoadWorld
result name they stand for, in one line that never quotes more than a few characters of a value.
"""

from dataclasses import dataclass, field
import math
import os
import re

from mobile_robot_kinematics.core.specs import shown
import numpy as np

MODES = ('trinary', 'scale', 'raw')
OCCUPIED, FREE, UNKNOWN = 100, 0, -1
TOPIC_OCCUPIED = 65  # a grid from a topic carries no thresholds: map_server's default 0.65
CLEARANCE_CAP = 64   # cells: the clearance a beam may jump is counted up to this far
# 2^26 cells (8192 x 8192: a 410 m square at 5 cm): a 4000 x 4000 SLAM map is a quarter of it.
# A loaded map costs about 20 bytes a cell (cells, what stops beams, clearance, the cast's grid).
MAX_CELLS = 1 << 26
MAX_KEYS = 32        # a map YAML has 7 keys; map_server ignores others, so a few more are read


class MapError(ValueError):
    """A map that cannot be loaded; ``code`` is the LoadWorld result's name."""

    def __init__(self, code, message):
        """Keep the LoadWorld code name (e.g. 'RESOURCE_PARSE_ERROR') with the message."""
        super().__init__(message)
        self.code = code


@dataclass(frozen=True, eq=False)
class GridMap:
    """An occupancy grid: data[row, col] with row 0 at the bottom, cells of ``resolution`` m."""

    data: np.ndarray          # int8 (height, width): 100 occupied, 0 free, -1 unknown, or scale
    resolution: float         # m per cell
    origin: tuple             # (x, y, yaw) of the bottom-left corner of cell (0, 0)
    occupied: np.ndarray = field(repr=False)  # bool (height, width): what stops beams and robots
    name: str = ''
    uri: str = ''
    resource_string: str = ''

    @property
    def height(self):
        """Return the number of rows."""
        return self.data.shape[0]

    @property
    def width(self):
        """Return the number of columns."""
        return self.data.shape[1]

    def to_grid(self, x, y):
        """Return world points (arrays x, y) in cell units of the grid (col, row as floats)."""
        ox, oy, yaw = self.origin
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = np.asarray(x, float) - ox, np.asarray(y, float) - oy
        return (c * dx + s * dy) / self.resolution, (-s * dx + c * dy) / self.resolution

    def cached(self, key, make):
        """Return what ``make()`` derives from this map, made once (the map never changes)."""
        cache = self.__dict__.setdefault('_cache', {})
        if key not in cache:
            cache[key] = make()
        return cache[key]

    def clearance(self):
        """
        Return, per cell, the Chebyshev distance in cells to the nearest occupied cell.

        Capped at CLEARANCE_CAP; a cell of clearance k has every cell nearer than k free, so
        anything inside it may move k - 1 cells in any direction without entering an occupied
        one (the beams' long steps). Computed once per map.
        """
        return self.cached('clearance', lambda: chebyshev_clearance(self.occupied, CLEARANCE_CAP))


def chebyshev_clearance(occupied, cap):
    """Return the capped Chebyshev distance (cells) from each cell to an occupied one (0 on it)."""
    height, width = occupied.shape
    reached = occupied.copy()
    distance = np.full(occupied.shape, cap, dtype=np.int32)
    distance[reached] = 0
    for k in range(1, cap):
        if reached.all():
            break
        grown = reached.copy()
        grown[1:, :] |= reached[:-1, :]
        grown[:-1, :] |= reached[1:, :]
        rows = grown.copy()
        grown[:, 1:] |= rows[:, :-1]
        grown[:, :-1] |= rows[:, 1:]
        distance[grown & ~reached] = k
        reached = grown
    if not occupied.any():
        distance[:] = cap
    return distance


def cells_from_pixels(gray, alpha, mode, negate, occupied_thresh, free_thresh):
    """Return the int8 cells (bottom row first) of an image (gray, alpha: uint8, top row first)."""
    gray = np.asarray(gray, dtype=np.uint8)
    if mode == 'raw':
        cells = gray.astype(np.int16)
        cells = np.where(cells <= OCCUPIED, cells, UNKNOWN).astype(np.int8)
    else:
        normalized = gray.astype(np.float32) / np.float32(255.0)
        occ = normalized if negate else np.float32(1.0) - normalized
        occupied_t, free_t = np.float32(occupied_thresh), np.float32(free_thresh)
        cells = np.full(gray.shape, UNKNOWN, dtype=np.int8)
        cells[occ >= occupied_t] = OCCUPIED
        cells[occ <= free_t] = FREE
        if mode == 'scale':
            between = (occ > free_t) & (occ < occupied_t)
            scaled = (occ - free_t) / (occupied_t - free_t) * np.float32(100.0)
            # std::round: halves away from zero (numpy rounds them to even)
            cells[between] = np.floor(scaled[between] + np.float32(0.5)).astype(np.int8)
        if alpha is not None:
            cells[np.asarray(alpha) < 255] = UNKNOWN
    return np.ascontiguousarray(cells[::-1])


def occupied_cells(cells, mode, occupied_thresh):
    """Return the cells that stop beams and robots (see the module docstring)."""
    if mode == 'raw':
        return cells >= math.ceil(100.0 * occupied_thresh - 1e-9)
    return cells == OCCUPIED


# yaml-cpp's as<double>: what std::istream >> double reads whole, or its words for inf and nan
DOUBLE = re.compile(r'[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?\Z')
SPECIAL = {'.inf': math.inf, '.Inf': math.inf, '.INF': math.inf, '+.inf': math.inf,
           '+.Inf': math.inf, '+.INF': math.inf, '-.inf': -math.inf, '-.Inf': -math.inf,
           '-.INF': -math.inf, '.nan': math.nan, '.NaN': math.nan, '.NAN': math.nan}


def as_double(value):
    """Return value as map_server's yaml-cpp reads a double, or None when it reads none."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str) and len(value) <= 64:
        text = value.strip()
        if text in SPECIAL:
            return SPECIAL[text]
        if DOUBLE.match(text):
            return float(text)
    return None


def _number(doc, key, where):
    value = as_double(doc.get(key))
    if value is None:
        raise MapError('RESOURCE_PARSE_ERROR', f'{where}: {key!r} must be a number (got '
                       f'{shown(doc.get(key))})')
    return value


def map_parameters(doc, where):
    """Return the checked fields of a map YAML document (a dict), or raise MapError."""
    if not isinstance(doc, dict) or 'image' not in doc or 'resolution' not in doc:
        raise MapError('UNSUPPORTED_FORMAT', f'{where}: not a map YAML (a map has image, '
                       'resolution, origin, negate, occupied_thresh and free_thresh)')
    if len(doc) > MAX_KEYS:
        raise MapError('RESOURCE_PARSE_ERROR', f'{where}: {len(doc)} keys: a map YAML has 7 '
                       f'(read up to {MAX_KEYS})')
    image = doc['image']
    if not isinstance(image, str) or not image or len(image) > 4096:
        raise MapError('RESOURCE_PARSE_ERROR', f'{where}: the image tag is empty (or over 4096 '
                       'characters)')
    for key in ('origin', 'negate', 'occupied_thresh', 'free_thresh'):
        if key not in doc:
            raise MapError('RESOURCE_PARSE_ERROR', f'{where}: {key!r} is missing')
    resolution = _number(doc, 'resolution', where)
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise MapError('RESOURCE_PARSE_ERROR', f'{where}: resolution must be a positive, finite '
                       f'number of metres per cell (got {shown(doc["resolution"])})')
    origin = doc['origin']
    values = ([as_double(v) for v in origin] if isinstance(origin, (list, tuple))
              and len(origin) == 3 else None)
    if values is None or not all(v is not None and math.isfinite(v) for v in values):
        raise MapError('RESOURCE_PARSE_ERROR', f'{where}: origin must be [x, y, yaw], 3 finite '
                       f'numbers (got {shown(origin)})')
    occupied_t = _number(doc, 'occupied_thresh', where)
    free_t = _number(doc, 'free_thresh', where)
    if not (0.0 <= free_t < occupied_t <= 1.0):
        raise MapError('RESOURCE_PARSE_ERROR', f'{where}: thresholds must hold 0 <= free_thresh '
                       f'< occupied_thresh <= 1 (got free_thresh {free_t}, occupied_thresh '
                       f'{occupied_t})')
    negate = doc['negate']
    if isinstance(negate, str) and negate.strip() in ('0', '1'):  # as<int> of a quoted digit
        negate = int(negate)
    if not isinstance(negate, (int, bool)) or negate not in (0, 1):
        raise MapError('RESOURCE_PARSE_ERROR', f'{where}: negate must be 0 or 1 (got '
                       f'{shown(negate)})')
    mode = doc.get('mode', 'trinary')
    if not isinstance(mode, str) or mode not in MODES:
        raise MapError('UNSUPPORTED_ELEMENTS', f'{where}: mode {shown(mode)} is not one of '
                       f'{", ".join(MODES)}')
    return {'image': image, 'resolution': resolution,
            'origin': tuple(values), 'negate': bool(negate),
            'occupied_thresh': occupied_t, 'free_thresh': free_t, 'mode': mode}


def check_extent(width, height, resolution, origin, where):
    """Raise MapError unless the cells are within MAX_CELLS and the map's far corner is finite."""
    cells = width * height
    if cells > MAX_CELLS:
        raise MapError('UNSUPPORTED_ASSETS', f'{where}: {width} x {height} = {cells} cells, over '
                       f'the limit of {MAX_CELLS}')
    x, y = origin[0], origin[1]
    if not (math.isfinite(x + width * resolution) and math.isfinite(y + height * resolution)):
        raise MapError('RESOURCE_PARSE_ERROR', f'{where}: the map reaches past any finite '
                       f'coordinate ({width} x {height} cells of {resolution:g} m from '
                       f'{x:g}, {y:g})')


def load_map(path, resource_string, read_text, read_yaml, read_image, name=''):
    """
    Load a map from its YAML file ``path``, or from the YAML text ``resource_string``.

    ``read_text(path)`` returns a file's text or raises OSError (cannot read it, with why) or
    UnicodeError; ``read_yaml(text)`` parses YAML (any exception: not YAML);
    ``read_image(path, max_cells)`` returns (gray, alpha or None) as uint8 arrays, top row first,
    or raises OSError (cannot read) or ValueError (cannot decode, or more than max_cells pixels).
    """
    if not path and not resource_string:
        raise MapError('NO_RESOURCE', 'both uri and resource_string are empty')
    where = shown_path(path) if path else 'resource_string'
    if path:
        try:
            text = read_text(path)
        except (OSError, UnicodeError) as error:
            raise MapError('RESOURCE_PARSE_ERROR', f'{where}: cannot be read ({reason(error)})'
                           ) from None
    else:
        text = resource_string
    try:
        doc = read_yaml(text)
    except Exception as error:  # noqa: B902 - any parser's error is the file's fault
        first = str(error).splitlines()[0][:200] if str(error) else type(error).__name__
        raise MapError('RESOURCE_PARSE_ERROR', f'{where}: not YAML ({first})') from None
    fields = map_parameters(doc, where)
    image = fields['image']
    if not os.path.isabs(image) and path:
        image = os.path.join(os.path.dirname(os.path.abspath(path)), image)
    try:
        gray, alpha = read_image(image, MAX_CELLS)
    except OSError as error:
        what = 'not found' if isinstance(error, FileNotFoundError) else \
            f'cannot be read ({reason(error)})'
        raise MapError('MISSING_ASSETS', f'{where}: image {shown_path(image)} {what}') from None
    except ValueError as error:
        raise MapError('UNSUPPORTED_ASSETS', f'{where}: image {shown_path(image)} cannot be '
                       f'decoded ({str(error)[:200]})') from None
    if gray.ndim != 2 or gray.size == 0:
        raise MapError('UNSUPPORTED_ASSETS', f'{where}: image {shown_path(image)} has no pixels')
    check_extent(gray.shape[1], gray.shape[0], fields['resolution'], fields['origin'], where)
    cells = cells_from_pixels(gray, alpha, fields['mode'], fields['negate'],
                              fields['occupied_thresh'], fields['free_thresh'])
    occupied = occupied_cells(cells, fields['mode'], fields['occupied_thresh'])
    if not name:
        name = os.path.splitext(os.path.basename(path))[0] if path else 'resource_string'
    return GridMap(cells, fields['resolution'], fields['origin'], occupied, name, path or '',
                   '' if path else resource_string)


def shown_path(path):
    """Return a path for a message: a long one cut to its first and last characters."""
    return path if len(path) <= 200 else f'{path[:100]}...{path[-60:]}'


def reason(error):
    """Return an OSError's words without the path it carries (the message names it once)."""
    return getattr(error, 'strerror', None) or str(error)[:200] or type(error).__name__


def grid_from_cells(data, resolution, origin, name='', occupied_value=TOPIC_OCCUPIED):
    """Return a GridMap of cells given as an OccupancyGrid gives them (row 0 at the bottom)."""
    data = np.asarray(data, dtype=np.int8)
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise MapError('RESOURCE_PARSE_ERROR', f'resolution must be positive and finite (got '
                       f'{resolution:g})')
    origin = tuple(float(v) for v in origin)
    if not all(math.isfinite(v) for v in origin):
        raise MapError('RESOURCE_PARSE_ERROR', f'origin must be finite (got {origin})')
    if data.ndim != 2 or data.size == 0:
        raise MapError('UNSUPPORTED_ASSETS', f'the grid has no cells (shape {data.shape})')
    check_extent(data.shape[1], data.shape[0], float(resolution), origin, name or 'the grid')
    return GridMap(data, float(resolution), origin, data >= occupied_value, name)
