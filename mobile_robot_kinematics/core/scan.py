"""
Laser scans cast exactly on an occupancy grid, for every beam of every robot in one pass.

A range is the distance from the scan origin along the beam to the boundary of the first
occupied cell the beam enters (``GridMap.occupied``), or inf when there is none within
range_max. Beams are traced cell by cell across cell boundaries (Amanatides and Woo's traversal,
so nothing is marched in steps and the hit is exact to rounding), and jump across open space by
the grid's Chebyshev clearance: a point in a cell of clearance k may move k - 1 cells in any
direction without entering an occupied cell. A beam through a cell corner enters the diagonal
cell and touches the two beside it: any of the three occupied is a hit at that corner. Unknown
cells and everything outside the grid let beams through. Other robots are seen by their
footprints (circles or polygons), also exactly.

Two paths give the same ranges bit for bit: a C kernel (``_cast.c``, built with the package and
loaded with ctypes) traces one beam at a time, several times faster; without it (a source tree
not built) all beams of all robots advance together as numpy arrays, each pass keeping only the
beams still travelling. ``KERNEL`` says which one casts.
"""

import ctypes

import numpy as np

CORNER = 1e-9  # cells: two boundary crossings closer than this are one corner
BANDS = np.array([1.0, 2.0, 4.0, 8.0, 16.0])  # m: bodies traced nearest band first
BEARING_ERROR = 2e-5  # rad: what _bearing may be off by (1e-5 and rounding)
HIDDEN = 1e-9  # m: a body is hidden behind ranges this much shorter than its nearest point


def _load_kernel():
    """Return the C kernel (ctypes) built beside this module, or None where it is not built."""
    try:
        from . import _cast
    except ImportError:
        return None
    library = ctypes.CDLL(_cast.__file__)
    i64, f64 = ctypes.c_int64, ctypes.c_double
    ptr = ctypes.c_void_p
    library.mrk_trace.restype = None
    library.mrk_trace.argtypes = [i64, ptr, ptr, ptr, ptr, f64, ptr, i64, i64, i64, i64, ptr]
    library.mrk_bodies.restype = None
    library.mrk_bodies.argtypes = [i64, ptr, ptr, ptr, ptr, i64, f64, f64, ptr, ptr, ptr, ptr,
                                   ptr, i64, ptr, ptr, ptr, ptr, i64, ptr]
    return library


_LIBRARY = _load_kernel()
KERNEL = 'c' if _LIBRARY is not None else 'numpy'


def _address(array):
    return array.ctypes.data


def beam_angles(angle_min, angle_max, angle_increment):
    """Return the beam angles of a scan, relative to the sensor (LaserScan's convention)."""
    count = int(np.floor((angle_max - angle_min) / angle_increment + 1e-9)) + 1
    return angle_min + angle_increment * np.arange(count)


def cast_grid(grid, x, y, angles, range_max, kernel=None):
    """
    Return the ranges [m] of beams from (x, y) at world angles ``angles`` on ``grid``.

    x, y: arrays of shape (R,), the scan origins in the map's world frame; angles: (R, B), or
    a pair (heading (R,), beams (B,)) for heading[:, None] + beams[None, :], whose directions
    are rotations of the beams' (two sines a scan and a beam, none per ray). Ranges beyond
    range_max are inf. ``kernel``: 'c' or 'numpy' (None: ``KERNEL``).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    gx, gy = grid.to_grid(x, y)
    if isinstance(angles, tuple):
        heading, beams = (np.asarray(v, float) for v in angles)
        shape = (heading.size, beams.size)
        dx, dy = _directions(heading - grid.origin[2], beams)
        dx, dy = dx.ravel(), dy.ravel()
    else:
        angles = np.asarray(angles, float)
        shape = angles.shape
        phi = angles.ravel() - grid.origin[2]
        dx, dy = np.cos(phi), np.sin(phi)
    ox = np.repeat(gx, shape[1]) if len(shape) == 2 else np.broadcast_to(gx, shape).ravel()
    oy = np.repeat(gy, shape[1]) if len(shape) == 2 else np.broadcast_to(gy, shape).ravel()
    limit = range_max / grid.resolution
    trace = _trace if (kernel or KERNEL) == 'numpy' else _trace_c
    t = trace(grid, ox, oy, dx, dy, limit)
    ranges = t * grid.resolution
    ranges[~(t <= limit)] = np.inf
    return ranges.reshape(shape)


def prepare(grid, kernel=None):
    """Make once what casting on ``grid`` needs (seconds for a large map): before a first scan."""
    if (kernel or KERNEL) == 'numpy':
        grid.cached('padded', lambda: _padded(grid.occupied, grid.clearance()))
    else:
        grid.cached('kernel grid', lambda: _kernel_grid(grid.clearance()))


def _directions(heading, beams):
    """Return (dx, dy) (R, B) of the angles heading[:, None] + beams[None, :], by rotation."""
    ch, sh = np.cos(heading)[:, None], np.sin(heading)[:, None]
    cb, sb = np.cos(beams)[None, :], np.sin(beams)[None, :]
    return ch * cb - sh * sb, sh * cb + ch * sb


def _entry(o, d, size):
    """Return (t_in, t_out) of rays o + t d through the slab [0, size] (inf where parallel)."""
    with np.errstate(divide='ignore', invalid='ignore'):
        a, b = (0.0 - o) / d, (size - o) / d
    t_in, t_out = np.minimum(a, b), np.maximum(a, b)
    parallel = d == 0.0
    inside = (o >= 0.0) & (o <= size)
    t_in[parallel] = np.where(inside[parallel], -np.inf, np.inf)
    t_out[parallel] = np.where(inside[parallel], np.inf, -np.inf)
    return t_in, t_out


def _padded(occupied, clearance):
    """Return (pad, stride, occupied, clearance) flat, with free cells around the grid."""
    height, width = occupied.shape
    pad = int(clearance.max()) + 1  # as wide as the longest step out of the grid
    stride = width + 2 * pad
    flat_occupied = np.zeros((height + 2 * pad, stride), bool)
    flat_occupied[pad:-pad, pad:-pad] = occupied
    flat_clearance = np.zeros((height + 2 * pad, stride), np.int32)
    flat_clearance[pad:-pad, pad:-pad] = clearance
    return pad, stride, flat_occupied.ravel(), flat_clearance.ravel()


def _trace_c(grid, ox, oy, dx, dy, limit):
    """``_trace`` by the C kernel, one beam at a time."""
    height, width = grid.occupied.shape
    pad, stride, clearance = grid.cached('kernel grid', lambda: _kernel_grid(grid.clearance()))
    ox, oy, dx, dy = (np.ascontiguousarray(v, float) for v in (ox, oy, dx, dy))
    hit = np.empty(ox.size)
    _LIBRARY.mrk_trace(ox.size, _address(ox), _address(oy), _address(dx), _address(dy),
                       float(limit), _address(clearance), pad, stride, width, height,
                       _address(hit))
    return hit


def _kernel_grid(clearance):
    """Return (pad, stride, clearance) for the C kernel: one byte a cell, 0 where occupied."""
    height, width = clearance.shape
    pad = int(clearance.max()) + 1
    stride = width + 2 * pad
    flat = np.ones((height + 2 * pad, stride), np.uint8)  # the free space around the map
    flat[pad:-pad, pad:-pad] = np.minimum(clearance, 255)
    return pad, stride, flat.ravel()


def _trace(grid, ox, oy, dx, dy, limit):
    """Return the distance in cells to the first occupied cell entered (inf: none by limit)."""
    occupied = grid.occupied
    height, width = occupied.shape
    hit = np.full(ox.size, np.inf)
    xi, xo = _entry(ox, dx, width)
    yi, yo = _entry(oy, dy, height)
    t = np.maximum(np.maximum(xi, yi), 0.0)
    end = np.minimum(np.minimum(xo, yo), limit)
    live = np.nonzero(t <= end)[0]
    # where each live beam starts: the cell it is in, or enters the grid by
    tl = t[live]
    col = np.clip(np.floor(ox[live] + tl * dx[live]).astype(np.int64), 0, width - 1)
    row = np.clip(np.floor(oy[live] + tl * dy[live]).astype(np.int64), 0, height - 1)
    first = occupied[row, col]
    hit[live[first]] = tl[first]
    keep = ~first
    live, col, row = live[keep], col[keep], row[keep]
    pad, stride, flat_occupied, flat_clearance = grid.cached(
        'padded', lambda: _padded(occupied, grid.clearance()))
    ox, oy, dx, dy, end = ox[live] + pad, oy[live] + pad, dx[live], dy[live], end[live]
    col, row = col + pad, row + pad
    sx, sy = np.where(dx >= 0.0, 1, -1), np.where(dy >= 0.0, 1, -1)
    with np.errstate(divide='ignore'):
        inv_x = np.where(dx != 0.0, 1.0 / dx, np.inf)
        inv_y = np.where(dy != 0.0, 1.0 / dy, np.inf)
    # a square's far side along x is at col + 0.5 + sx (k - 0.5) = col + sx k + (1 - sx) / 2
    bx, by = ox - 0.5 * (1 - sx), oy - 0.5 * (1 - sy)
    lo, hi = pad, (width + pad, height + pad)
    # each beam's state as two arrays' columns: one fancy index drops the beams that ended
    floats = np.stack([ox, oy, dx, dy, end, inv_x, inv_y, bx, by])
    ints = np.stack([live, col, row, sx, sy])
    while ints.shape[1]:
        ox, oy, dx, dy, end, inv_x, inv_y, bx, by = floats
        live, col, row, sx, sy = ints
        # every cell nearer than k (Chebyshev) to this one is free: cross that whole square
        k = flat_clearance[row * stride + col]
        kx, ky = sx * k, sy * k
        tx = (col + kx - bx) * inv_x
        ty = (row + ky - by) * inv_y
        tn = np.minimum(tx, ty)
        corner = np.abs(tx - ty) <= CORNER
        reach = k - 1
        c_in = np.floor(ox + tn * dx).astype(np.int64)
        r_in = np.floor(oy + tn * dy).astype(np.int64)
        np.clip(c_in, col - reach, col + reach, out=c_in)
        np.clip(r_in, row - reach, row + reach, out=r_in)
        col = ints[1] = np.where((tx < ty) | corner, col + kx, c_in)
        row = ints[2] = np.where((ty < tx) | corner, row + ky, r_in)
        index = row * stride + col
        hits = flat_occupied[index]
        if corner.any():  # the two cells beside the corner, touched there
            c = np.nonzero(corner)[0]
            hits[c] |= flat_occupied[index[c] - sy[c] * stride] | flat_occupied[index[c] - sx[c]]
        ok = tn <= end
        found = hits & ok
        if found.any():
            hit[live[found]] = tn[found]
        keep = ok & ~hits & (col >= lo) & (col < hi[0]) & (row >= lo) & (row < hi[1])
        if not keep.all():
            kept = np.flatnonzero(keep)
            floats, ints = floats.take(kept, axis=1), ints.take(kept, axis=1)
    return hit


def cast_bodies(x, y, heading, beams, ranges, range_max, cx, cy, radius, own, polygons=None,
                kernel=None):
    """
    Lower ``ranges`` (R, B) to where beams from (x, y) first meet another robot's footprint.

    x, y, heading: (R,) the scan origins and headings; beams: (B,) evenly spaced angles from
    the heading (inf in ``ranges``: nothing up to range_max); bodies: (C,) centres and the
    radii of the discs that hold them; own: (R,) each origin's own body (-1: none).
    ``polygons``: None (every body its disc), or (C, E, 2) world vertices, NaN rows for a body
    that is a disc. Only the beams that can reach a body are traced: per pair of a scan and a
    body within its longest range, those within tan(asin(radius / distance)) of its bearing
    (a bound on the half angle, cheaper than asin) widened by the bearing's own error
    (BEARING_ERROR; the hit test decides), and none to a body that every such beam ends
    before (a wall or a nearer body hides it). ``kernel``: 'c' or 'numpy' (None: ``KERNEL``).
    """
    x, y, heading = (np.asarray(v, float) for v in (x, y, heading))
    cx, cy, radius = (np.asarray(v, float) for v in (cx, cy, radius))
    if x.size == 0 or cx.size == 0:
        return ranges
    work = np.ascontiguousarray(ranges, float)  # lowered in place, then copied back
    cast = _bodies_c if (kernel or KERNEL) == 'c' else _bodies_numpy
    cast(x, y, heading, beams, work, range_max, cx, cy, radius, np.asarray(own, np.int64),
         polygons)
    if work is not ranges:
        ranges[...] = work
    return ranges


def _bodies_numpy(x, y, heading, beams, ranges, range_max, cx, cy, radius, own, polygons):
    """``cast_bodies`` in numpy: every pair near enough at once, the nearest bodies first."""
    reach, base, per_beam, (cos_h, sin_h, cos_b, sin_b) = _windows(heading, beams, ranges,
                                                                   range_max)
    count = beams.size
    rx, ry = cx[None, :] - x[:, None], cy[None, :] - y[:, None]         # (R, C)
    d2 = rx * rx + ry * ry
    near = (d2 < (reach[:, None] + radius[None, :]) ** 2) & (d2 > (radius * radius)[None, :])
    mine = own >= 0
    near[np.nonzero(mine)[0], own[mine]] = False  # a scan does not see its own robot
    a, c = np.nonzero(near)
    if a.size == 0:
        return
    px, py = rx[a, c], ry[a, c]
    dist = np.sqrt(d2[a, c])
    half = _half(radius[c], d2[a, c])
    bearing = _bearing(py, px, base[a])
    windows = []  # per turn (the body's beams, a turn either way too, near the seam)
    for turn in (0, 1, -1):
        centre = bearing + turn * 2.0 * np.pi if turn else bearing
        k_lo = np.ceil((centre - half - BEARING_ERROR) * per_beam).astype(np.int64)
        k_hi = np.floor((centre + half + BEARING_ERROR) * per_beam).astype(np.int64)
        k_lo, k_hi = np.maximum(k_lo, 0), np.minimum(k_hi, count - 1)
        windows.append((k_lo, k_hi, np.maximum(k_hi - k_lo + 1, 0)))
    (lo, hi, beams_in), (_, _, after), (_, _, before) = windows
    shaped = None if polygons is None else ~np.isnan(polygons[:, 0, 0])
    flat = ranges.reshape(-1)
    # nearest bodies first: the beams they stop need not be traced to the bodies behind them
    band = np.searchsorted(BANDS, dist)
    order = np.argsort(band, kind='stable')
    edges = np.searchsorted(band[order], np.arange(BANDS.size + 2))
    for start, stop in zip(edges[:-1].tolist(), edges[1:].tolist()):
        if start == stop:
            continue
        pick = order[start:stop]
        narrow = (after[pick] == 0) & (before[pick] == 0) & (beams_in[pick] <= 6)
        if narrow.any():  # hidden: every beam that could reach the body ends before it
            k0 = np.minimum(lo[pick], count - 1)
            k1 = np.maximum(hi[pick], k0)
            rows = a[pick]
            window = ranges[rows, k0]
            for j in range(1, 6):
                window = np.maximum(window, ranges[rows, np.minimum(k0 + j, k1)])
            pick = pick[~narrow | (dist[pick] - radius[c[pick]] - HIDDEN < window)]
        for k_lo, k_hi, width in windows:
            k_lo, width = k_lo[pick], width[pick]
            if not width.any():
                continue
            p = np.repeat(pick, width)
            kk = np.repeat(k_lo, width) + (np.arange(p.size)
                                           - np.repeat(np.cumsum(width) - width, width))
            ch, sh, cb, sb = cos_h[a[p]], sin_h[a[p]], cos_b[kk], sin_b[kk]
            dx, dy = ch * cb - sh * sb, sh * cb + ch * sb  # heading + beam, as _directions
            qx, qy = px[p], py[p]
            along = dx * qx + dy * qy
            half2 = radius[c[p]] ** 2 - (qx * qx + qy * qy - along * along)
            t = np.where((half2 >= 0.0) & (along > 0.0), along - np.sqrt(np.abs(half2)), np.inf)
            if shaped is not None:
                poly = np.nonzero(shaped[c[p]])[0]
                if poly.size:
                    t[poly] = _ray_polygon(x[a[p[poly]]], y[a[p[poly]]], dx[poly], dy[poly],
                                           polygons[c[p[poly]]])
            hit = np.isfinite(t)
            np.minimum.at(flat, a[p][hit] * count + kk[hit], t[hit])


def _half(radius, d2):
    """Return tan(asin(r / d)) = r / sqrt(d2 - r2), at least the half angle a disc subtends."""
    half = radius / np.sqrt(d2 - radius * radius)
    return np.where(half < np.pi, half, np.pi)


def _atan_unit(z):
    """Return atan(z) on [0, 1] within 1e-5 rad (Abramowitz and Stegun 4.4.49)."""
    z2 = z * z
    inner = -0.0851330 + z2 * 0.0208351
    return z * (0.9998660 + z2 * (-0.3302995 + z2 * (0.1801410 + z2 * inner)))


def _bearing(y, x, base):
    """Return atan2(y, x) - base in [0, 2 pi) within BEARING_ERROR: the windows widen by it."""
    ax, ay = np.abs(x), np.abs(y)
    wide = ax >= ay
    a = _atan_unit(np.where(wide, ay, ax) / np.where(wide, ax, ay))
    a = np.where(wide, a, np.pi / 2 - a)
    a = np.where(x < 0.0, np.pi - a, a)
    b = np.where(y < 0.0, -a, a) - base
    b = np.where(b < 0.0, b + 2.0 * np.pi, b)
    return np.where(b < 0.0, b + 2.0 * np.pi, b)


def _bodies_c(x, y, heading, beams, ranges, range_max, cx, cy, radius, own, polygons):
    """``cast_bodies`` by the C kernel, every pair in one call (``ranges`` lowered in place)."""
    reach, base, per_beam, sines = _windows(heading, beams, ranges, range_max)
    x, y, base, reach, cx, cy, radius, cos_h, sin_h, cos_b, sin_b = (
        np.ascontiguousarray(v, float) for v in (x, y, base, reach, cx, cy, radius, *sines))
    own = np.ascontiguousarray(own, np.int64)
    shapes = None if polygons is None else np.ascontiguousarray(polygons, float)
    _LIBRARY.mrk_bodies(x.size, _address(x), _address(y), _address(base), _address(reach),
                        beams.size, float(per_beam), BEARING_ERROR, _address(cos_h),
                        _address(sin_h), _address(cos_b), _address(sin_b), _address(ranges),
                        cx.size, _address(cx), _address(cy), _address(radius), _address(own),
                        0 if shapes is None else shapes.shape[1],
                        None if shapes is None else _address(shapes))


def _windows(heading, beams, ranges, range_max):
    """
    Return what both paths find the bodies' beams by.

    Each scan's longest range and first beam in [0, 2 pi), 1 / beam spacing, and the sines
    (cos, sin of the headings, cos, sin of the beams) whose rotation is each beam's direction.
    """
    reach = np.where(np.isfinite(ranges), ranges, range_max).max(axis=1)   # (R,)
    base = np.mod(heading + beams[0], 2.0 * np.pi)
    per_beam = 1.0 / (beams[1] - beams[0]) if beams.size > 1 else 1.0 / (2.0 * np.pi)
    sines = (np.cos(heading), np.sin(heading), np.cos(beams), np.sin(beams))
    return reach, base, per_beam, sines


def _ray_polygon(x, y, dx, dy, vertices):
    """Return the distance along each ray (x, y) + t (dx, dy) to its polygon's boundary."""
    ax, ay = vertices[:, :, 0], vertices[:, :, 1]                  # (n, E)
    ex, ey = np.roll(ax, -1, axis=1) - ax, np.roll(ay, -1, axis=1) - ay
    wx, wy = ax - x[:, None], ay - y[:, None]
    den = dx[:, None] * ey - dy[:, None] * ex
    with np.errstate(divide='ignore', invalid='ignore'):
        t = (wx * ey - wy * ex) / den
        s = (wx * dy[:, None] - wy * dx[:, None]) / den
    t[(den == 0.0) | ~(s >= 0.0) | ~(s <= 1.0) | ~(t >= 0.0)] = np.inf
    return t.min(axis=1)
