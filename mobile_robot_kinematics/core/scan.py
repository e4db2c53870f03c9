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

All beams of all robots advance together as numpy arrays; each pass keeps only the beams still
travelling, so a pass costs what is left to trace.
"""

import numpy as np

CORNER = 1e-9  # cells: two boundary crossings closer than this are one corner
SECTOR = 8     # beams: the blocks whose longest range tells whether a robot may be seen


def beam_angles(angle_min, angle_max, angle_increment):
    """Return the beam angles of a scan, relative to the sensor (LaserScan's convention)."""
    count = int(np.floor((angle_max - angle_min) / angle_increment + 1e-9)) + 1
    return angle_min + angle_increment * np.arange(count)


def cast_grid(grid, x, y, angles, range_max):
    """
    Return the ranges [m] of beams from (x, y) at world angles ``angles`` on ``grid``.

    x, y: arrays of shape (R,), the scan origins in the map's world frame; angles: (R, B).
    Ranges beyond range_max are inf.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    angles = np.asarray(angles, float)
    shape = angles.shape
    gx, gy = grid.to_grid(x, y)
    ox = np.repeat(gx, shape[1]) if angles.ndim == 2 else np.broadcast_to(gx, shape).ravel()
    oy = np.repeat(gy, shape[1]) if angles.ndim == 2 else np.broadcast_to(gy, shape).ravel()
    phi = angles.ravel() - grid.origin[2]
    dx, dy = np.cos(phi), np.sin(phi)
    limit = range_max / grid.resolution
    t = _trace(grid.occupied, grid.clearance(), ox, oy, dx, dy, limit)
    ranges = t * grid.resolution
    ranges[~(t <= limit)] = np.inf
    return ranges.reshape(shape)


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


def _trace(occupied, clearance, ox, oy, dx, dy, limit):
    """Return the distance in cells to the first occupied cell entered (inf: none by limit)."""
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
    ox, oy, dx, dy, end = ox[live], oy[live], dx[live], dy[live], end[live]
    sx, sy = np.where(dx >= 0.0, 1, -1), np.where(dy >= 0.0, 1, -1)
    with np.errstate(divide='ignore'):
        inv_x = np.where(dx != 0.0, 1.0 / dx, np.inf)
        inv_y = np.where(dy != 0.0, 1.0 / dy, np.inf)
    # free cells around the grid, as wide as the longest step out of it: lookups need no clip
    pad = int(clearance.max()) + 1
    stride = width + 2 * pad
    padded = np.zeros((height + 2 * pad, stride), bool)
    padded[pad:-pad, pad:-pad] = occupied
    padded = padded.ravel()
    square = np.zeros((height + 2 * pad, stride), clearance.dtype)
    square[pad:-pad, pad:-pad] = clearance
    square = square.ravel()
    col, row = col + pad, row + pad
    while live.size:
        # every cell nearer than k (Chebyshev) to this one is free: cross that whole square
        k = square[row * stride + col]
        half = k - 0.5
        tx = (col + (0.5 - pad) + sx * half - ox) * inv_x
        ty = (row + (0.5 - pad) + sy * half - oy) * inv_y
        tn = np.minimum(tx, ty)
        corner = np.abs(tx - ty) <= CORNER
        reach = k - 1
        c_in = np.floor(ox + tn * dx).astype(np.int64) + pad
        r_in = np.floor(oy + tn * dy).astype(np.int64) + pad
        np.clip(c_in, col - reach, col + reach, out=c_in)
        np.clip(r_in, row - reach, row + reach, out=r_in)
        col = np.where((tx < ty) | corner, col + sx * k, c_in)
        row = np.where((ty < tx) | corner, row + sy * k, r_in)
        hits = padded[row * stride + col]
        if corner.any():  # the two cells beside the corner, touched there
            c = np.nonzero(corner)[0]
            hits[c] |= (padded[(row[c] - sy[c]) * stride + col[c]]
                        | padded[row[c] * stride + col[c] - sx[c]])
        ok = tn <= end
        found = hits & ok
        hit[live[found]] = tn[found]
        keep = ~hits & ok & (col >= pad) & (col < width + pad) & (row >= pad) & (
            row < height + pad)
        if not keep.all():
            live, col, row = live[keep], col[keep], row[keep]
            ox, oy, dx, dy, end = ox[keep], oy[keep], dx[keep], dy[keep], end[keep]
            sx, sy, inv_x, inv_y = sx[keep], sy[keep], inv_x[keep], inv_y[keep]
    return hit


def cast_discs(x, y, heading, beams, ranges, cx, cy, radius, own):
    """
    Lower ``ranges`` (R, B) to where beams from (x, y) first meet another robot's disc.

    x, y, heading: (R,) the scan origins and headings; beams: (B,) evenly spaced angles from
    the heading; discs: (C,) centres and radii; own: (R,) each origin's own disc (-1: none).
    Only the beams that can reach a disc are traced: per pair of a scan and a disc within its
    longest range, those within asin(radius / distance) of the disc's bearing.
    """
    x, y, heading = (np.asarray(v, float) for v in (x, y, heading))
    cx, cy, radius = (np.asarray(v, float) for v in (cx, cy, radius))
    if x.size == 0 or cx.size == 0:
        return ranges
    reach = np.where(np.isfinite(ranges), ranges, np.inf).max(axis=1)   # (R,)
    rx, ry = cx[None, :] - x[:, None], cy[None, :] - y[:, None]         # (R, C)
    dist = np.hypot(rx, ry)
    near = dist - radius[None, :] < np.minimum(reach, 1e300)[:, None]
    near[np.arange(x.size)[own >= 0], own[own >= 0]] = False
    near &= dist > radius[None, :]  # an origin inside a disc (its own) sees out of it
    a, c = np.nonzero(near)
    if a.size == 0:
        return ranges
    first, count = beams[0], beams.size
    step = (beams[1] - beams[0]) if count > 1 else 1.0
    half = np.arcsin(np.minimum(radius[c] / dist[a, c], 1.0))
    bearing = np.mod(np.arctan2(ry[a, c], rx[a, c]) - heading[a] - first, 2.0 * np.pi)
    # hidden behind a wall: every beam of the sectors around the disc ends before it
    lo = np.floor((bearing - half) / step).astype(np.int64)
    hi = np.ceil((bearing + half) / step).astype(np.int64)
    sectors = -(-count // SECTOR)
    padded = np.full((x.size, sectors * SECTOR), np.inf)
    padded[:, :count] = ranges
    far = padded.reshape(x.size, sectors, SECTOR).max(axis=2)
    s0, s1 = lo // SECTOR, hi // SECTOR
    known = (lo >= 0) & (hi < count) & (s1 - s0 <= 2)
    s0c, s1c = np.clip(s0, 0, sectors - 1), np.clip(s1, 0, sectors - 1)
    window = np.maximum(np.maximum(far[a, s0c], far[a, s1c]),
                        far[a, np.minimum(s0c + 1, s1c)])
    seen = ~known | (dist[a, c] - radius[c] < window)
    a, c, half, bearing = a[seen], c[seen], half[seen], bearing[seen]
    flat = ranges.reshape(-1)
    for turn in (-2.0 * np.pi, 0.0, 2.0 * np.pi):  # the disc's beams, a turn either way too
        lo = np.maximum(np.ceil((bearing + turn - half) / step - 1e-9), 0).astype(np.int64)
        hi = np.minimum(np.floor((bearing + turn + half) / step + 1e-9),
                        count - 1).astype(np.int64)
        width = np.maximum(hi - lo + 1, 0)
        if not width.any():
            continue
        p = np.repeat(np.arange(a.size), width)
        kk = lo[p] + (np.arange(p.size) - np.repeat(np.cumsum(width) - width, width))
        angle = heading[a[p]] + beams[kk]
        dx, dy = np.cos(angle), np.sin(angle)
        px, py = rx[a[p], c[p]], ry[a[p], c[p]]
        along = dx * px + dy * py
        half2 = radius[c[p]] ** 2 - (px * px + py * py - along * along)
        hit = (half2 >= 0.0) & (along > 0.0)
        t = along[hit] - np.sqrt(half2[hit])
        np.minimum.at(flat, a[p][hit] * count + kk[hit], t)
    return ranges


def cast_segments(x, y, angles, ax, ay, bx, by, owner, skip):
    """
    Return the ranges of beams from (x, y) to the nearest segment (a -> b) each crosses.

    Segments are polygon footprints' edges (S,), ``owner`` the robot of each; a beam ignores its
    own robot's edges (``skip``, (R,)). inf where no edge is crossed.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    dx, dy = np.cos(angles)[:, :, None], np.sin(angles)[:, :, None]   # (R, B, 1)
    ex, ey = (np.asarray(bx) - ax)[None, None, :], (np.asarray(by) - ay)[None, None, :]
    wx = (np.asarray(ax)[None, :] - x[:, None])[:, None, :]           # (R, 1, S)
    wy = (np.asarray(ay)[None, :] - y[:, None])[:, None, :]
    den = dx * ey - dy * ex
    with np.errstate(divide='ignore', invalid='ignore'):
        t = (wx * ey - wy * ex) / den
        s = (wx * dy - wy * dx) / den
    bad = (den == 0.0) | (s < 0.0) | (s > 1.0) | (t < 0.0)
    own = np.asarray(owner)[None, None, :] == np.asarray(skip)[:, None, None]
    t = np.where(bad | own, np.inf, t)
    return t.min(axis=2) if t.shape[2] else np.full(angles.shape, np.inf)
