"""
Contacts: robots (discs of their footprint's radius) against occupied cells and each other.

A disc overlaps the map when an occupied cell's square comes nearer its centre than its radius
(touching is no overlap). A tick's motion is checked along the whole straight step from the
pose before to the pose after, at points at most half a cell (or half a radius) apart, so no
robot passes through a one-cell wall however fast it goes; the first point that overlaps is
then bisected to within ``TOLERANCE`` of the contact, and the robot is held at the last pose
that does not. Against the other robots the first touch over the step is solved exactly (a
quadratic per pair in their relative motion), so no robot passes through another either.
Numpy only; the ``World`` applies it after every tick.
"""

from mobile_robot_kinematics.core.events import Event, PlantEvent
from mobile_robot_kinematics.core.specs import shown
import numpy as np

TOLERANCE = 1e-4  # m: how close to the contact a stopped robot stands
BISECTIONS = 24


def grid_overlaps(grid, x, y, radius):
    """Return, per disc (x, y, radius: arrays), True when it overlaps an occupied cell."""
    x, y = np.atleast_1d(np.asarray(x, float)), np.atleast_1d(np.asarray(y, float))
    radius = np.broadcast_to(np.asarray(radius, float), x.shape)
    out = np.zeros(x.shape, bool)
    if grid is None or x.size == 0:
        return out
    res = grid.resolution
    height, width = grid.occupied.shape
    gx, gy, col, row, inside, clearance = _cells(grid, x, y)
    # far from every wall (or outside the grid, beyond its reach): no overlap
    reach = np.ceil(radius / res).astype(np.int64) + 1
    near = np.nonzero(inside & ((clearance - 1) * res < radius)
                      | ~inside & (col >= -reach) & (col < width + reach)
                      & (row >= -reach) & (row < height + reach))[0]
    if near.size == 0:
        return out
    span = int(reach[near].max())
    offsets = np.arange(-span, span + 1)
    cols = col[near, None, None] + offsets[None, None, :]       # (n, 1, m)
    rows = row[near, None, None] + offsets[None, :, None]       # (n, m, 1)
    cols, rows = np.broadcast_arrays(cols, rows)
    valid = (cols >= 0) & (cols < width) & (rows >= 0) & (rows < height)
    occupied = np.zeros(cols.shape, bool)
    occupied[valid] = grid.occupied[rows[valid], cols[valid]]
    # distance in cells from the centre to each cell's square
    ex = np.maximum(np.abs(gx[near, None, None] - (cols + 0.5)) - 0.5, 0.0)
    ey = np.maximum(np.abs(gy[near, None, None] - (rows + 0.5)) - 0.5, 0.0)
    d2 = (ex * ex + ey * ey) * res * res
    r2 = (radius[near] ** 2)[:, None, None]
    out[near] = np.any(occupied & (d2 < r2 - 1e-12), axis=(1, 2))
    return out


def _cells(grid, x, y):
    """Return (gx, gy, col, row, inside, clearance) of points: clearance 0 outside the grid."""
    gx, gy = grid.to_grid(x, y)
    col, row = np.floor(gx).astype(np.int64), np.floor(gy).astype(np.int64)
    height, width = grid.occupied.shape
    inside = (col >= 0) & (col < width) & (row >= 0) & (row < height)
    clearance = np.zeros(col.shape, np.int64)
    clearance[inside] = grid.clearance()[row[inside], col[inside]]
    return gx, gy, col, row, inside, clearance


def cut(grid, before, after, radius, others=None):
    """
    Return (poses, touched, stop) after the steps before -> after ((N, 3)) are cut at contact.

    ``stop``: the fraction of its step each robot ran (1: all of it). ``touched`` is a list of
    (row, what): 'map' or ('robot', index of the other disc in
    ``others``), for every robot held short of its step. ``others`` = (x, y, radius) of the
    discs to keep clear of (standing where the tick leaves them), each robot's own disc
    excluded by index when ``others`` holds the same rows first; or (x, y, radius, x0, y0,
    stop): each disc runs at a steady speed from (x0, y0) towards (x, y) over the tick and
    stands from the fraction ``stop`` of it on (1: it ran its whole step).
    """
    before, after = np.asarray(before, float), np.asarray(after, float)
    radius = np.broadcast_to(np.asarray(radius, float), before.shape[:1])
    poses, touched = after.copy(), []
    n = before.shape[0]
    stop = np.ones(n)  # the fraction of its step each robot runs before it stands
    if n == 0:
        return poses, touched, stop
    step = np.hypot(*(after[:, :2] - before[:, :2]).T)
    # far from every wall: the whole step stays in the free square around its start cell
    clear = _cells(grid, before[:, 0], before[:, 1])[5]
    near = np.nonzero((clear - 1) * grid.resolution < radius + step)[0]
    spacing = np.minimum(0.5 * grid.resolution, 0.5 * np.maximum(radius, grid.resolution))
    count = int(np.ceil((step[near] / spacing[near]).max())) if near.size else 0
    fractions = np.linspace(0.0, 1.0, count + 1)[1:] if count else np.array([1.0])
    first = np.full(n, -1)
    first[np.setdiff1d(np.arange(n), near)] = -2  # not sampled
    for k, s in enumerate(fractions if near.size else ()):
        open_rows = np.nonzero(first == -1)[0]
        p = before[open_rows, :2] + s * (after[open_rows, :2] - before[open_rows, :2])
        bad = grid_overlaps(grid, p[:, 0], p[:, 1], radius[open_rows])
        first[open_rows[bad]] = k
    rows = np.nonzero(first >= 0)[0]
    if rows.size:
        lo = np.where(first[rows] > 0, fractions[np.maximum(first[rows] - 1, 0)], 0.0)
        hi = fractions[first[rows]]
        a, b = before[rows, :2], after[rows, :2]
        for _ in range(BISECTIONS):
            mid = 0.5 * (lo + hi)
            p = a + mid[:, None] * (b - a)
            bad = grid_overlaps(grid, p[:, 0], p[:, 1], radius[rows])
            hi, lo = np.where(bad, mid, hi), np.where(bad, lo, mid)
            if np.all((hi - lo) * step[rows] < TOLERANCE):
                break
        poses[rows, :2] = a + lo[:, None] * (b - a)
        touched += [(int(i), 'map') for i in rows]
        stop[rows] = lo
    if others is not None and len(others[0]) > 1:
        stop = _cut_at_robots(before, after, stop, radius, others, touched)
        poses[:, :2] = before[:, :2] + stop[:, None] * (after[:, :2] - before[:, :2])
    return poses, touched, stop


def _cut_at_robots(before, after, stop, radius, others, touched):
    """
    Return where (a fraction of its step) each robot stops at its first touch of another disc.

    Every disc runs its step at a steady speed and stands from its stop on: this call's own
    robots from ``before`` towards ``after`` (``stop``: where the walls hold them), the others
    as ``others`` says. Between two discs' stops their relative motion is straight, so their
    first touch is the smaller root of a quadratic on one of two pieces: exact, however long
    the step. A robot that starts touching may only move away. A robot stopped earlier stands
    where another may now meet it: the cut is repeated until no robot touches anything before
    its stop (each repeat only moves stops earlier).
    """
    n = before.shape[0]
    ox, oy, orad = (np.asarray(v, float) for v in others[:3])
    if len(others) > 3:
        sx, sy, ostop = (np.asarray(v, float) for v in others[3:])
    else:
        sx, sy, ostop = ox, oy, np.ones(ox.size)
    x0 = np.concatenate([before[:, 0], sx[n:]])
    y0 = np.concatenate([before[:, 1], sy[n:]])
    ex = np.concatenate([after[:, 0] - before[:, 0], ox[n:] - sx[n:]])
    ey = np.concatenate([after[:, 1] - before[:, 1], oy[n:] - sy[n:]])
    radii = np.concatenate([radius, orad[n:]])
    stops = np.concatenate([stop, ostop[n:]])
    length = np.hypot(ex, ey)
    by_row = dict(touched)
    for _ in range(n + 1):
        rows = np.nonzero((stops[:n] > 0.0) & (length[:n] > 0.0))[0]
        if rows.size == 0:
            break
        t, who = _first_touch(rows, x0, y0, ex, ey, length, stops, radii)
        hit = t < stops[rows]
        if not hit.any():
            break
        rows, t, who = rows[hit], t[hit], who[hit]
        stops[rows] = np.where(t > 0.0, np.maximum(t - TOLERANCE / length[rows], 0.0), 0.0)
        by_row.update({int(i): ('robot', int(j)) for i, j in zip(rows, who)})
    touched[:] = list(by_row.items())
    return stops[:n]


def _first_touch(rows, x0, y0, ex, ey, length, stops, radii):
    """
    Return (t, who): when (0..1 of the tick) each disc of ``rows`` first touches another.

    who: the other disc (t = inf, who = -1: none). Disc k runs from (x0, y0)[k] by
    (ex, ey)[k] (``length`` long) a tick and stands from stops[k] on. A disc that starts
    touching another and nears it: t = 0.
    """
    wx, wy = x0[rows, None] - x0[None, :], y0[rows, None] - y0[None, :]   # (M, K) at the start
    span = length[rows] + radii[rows] + length.max() + radii.max()  # (M,): beyond, none meet
    m, k = np.nonzero(wx * wx + wy * wy < (span * span)[:, None])
    keep = k != rows[m]
    m, k = m[keep], k[keep]
    t = np.full(rows.size, np.inf)
    who = np.full(rows.size, -1)
    if m.size == 0:
        return t, who
    i = rows[m]
    px, py, reach = wx[m, k], wy[m, k], (radii[i] + radii[k]) ** 2
    first, last = np.minimum(stops[i], stops[k]), np.maximum(stops[i], stops[k])
    i_first = stops[i] <= stops[k]
    # piece 1, both running; piece 2, the one that stopped first standing
    pieces = [(px, py, ex[i] - ex[k], ey[i] - ey[k], 0.0, first),
              (np.where(i_first, px + stops[i] * ex[i], px - stops[k] * ex[k]),
               np.where(i_first, py + stops[i] * ey[i], py - stops[k] * ey[k]),
               np.where(i_first, -ex[k], ex[i]), np.where(i_first, -ey[k], ey[i]), first, last)]
    pair = np.full(m.size, np.inf)
    for cx, cy, vx, vy, begin, end in pieces:
        qa = vx * vx + vy * vy
        qb = 2.0 * (cx * vx + cy * vy)
        qc = cx * cx + cy * cy - reach
        disc = qb * qb - 4.0 * qa * qc
        with np.errstate(invalid='ignore', divide='ignore'):
            root = (-qb - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * qa)
        ok = (qa > 0.0) & (disc >= 0.0) & (root >= begin) & (root < end)
        pair = np.minimum(pair, np.where(ok, root, np.inf))
    vx0 = np.where(stops[i] > 0.0, ex[i], 0.0) - np.where(stops[k] > 0.0, ex[k], 0.0)
    vy0 = np.where(stops[i] > 0.0, ey[i], 0.0) - np.where(stops[k] > 0.0, ey[k], 0.0)
    nearing = px * vx0 + py * vy0 < 0.0
    pair[(px * px + py * py - reach <= 1e-12) & nearing] = 0.0  # touching at the start
    order = np.lexsort((pair, m))  # per disc, its earliest touch first
    m, k, pair = m[order], k[order], pair[order]
    head = np.r_[True, m[1:] != m[:-1]]
    t[m[head]], who[m[head]] = pair[head], k[head]
    who[~np.isfinite(t)] = -1
    return t, who


def bodies(groups):
    """Return (entities, x, y, radius) of the robots of ``groups``, in their order."""
    robots = [e for group in groups for e in group.entities]
    eta = np.concatenate([g.plant.eta for g in groups]) if robots else np.zeros((0, 3))
    radius = np.concatenate([np.full(len(g.entities), g.config.footprint_radius())
                             for g in groups]) if robots else np.zeros(0)
    return robots, eta[:, 0], eta[:, 1], radius


def footprints(groups):
    """Return the polygon footprints in the world (C, E, 2), NaN for discs; None: all discs."""
    shapes = [g.config.footprint_polygon() for g in groups]
    if not any(shapes):
        return None
    edges = max(len(shape) for shape in shapes if shape)
    out = []
    for group, shape in zip(groups, shapes):
        eta = group.plant.eta
        if not shape:
            out.append(np.full((len(eta), edges, 2), np.nan))
            continue
        local = np.array(shape + shape[-1:] * (edges - len(shape)))  # (E, 2), last repeated
        c, s = np.cos(eta[:, 2])[:, None], np.sin(eta[:, 2])[:, None]
        out.append(np.stack([eta[:, 0:1] + c * local[:, 0] - s * local[:, 1],
                             eta[:, 1:2] + s * local[:, 0] + c * local[:, 1]], axis=2))
    return np.concatenate(out)


def settle(grid, groups, colliding, before):
    """
    Hold every robot of the ``colliding`` groups at its first contact of this tick.

    ``before``: each colliding group's poses at the start of its step. Returns
    [(group, events)]: CONTACT when a robot starts touching (the map, or the robot it names),
    CONTACT_ENDED when a command led it away; each entity's ``touching`` says what it touches.
    """
    robots, x, y, radius = bodies(groups)
    offsets, k = {}, 0
    for group in groups:
        offsets[id(group)], k = k, k + len(group.entities)
    # every robot runs from where it stood before the tick towards (x, y), to its stop
    x0, y0, stop = x.copy(), y.copy(), np.ones(x.size)
    for group, eta0 in zip(colliding, before):
        first = offsets[id(group)]
        x0[first:first + len(eta0)], y0[first:first + len(eta0)] = eta0[:, 0], eta0[:, 1]
    reports = []
    for group, eta0 in zip(colliding, before):
        if not np.any(group.plant.eta[:, :2] != eta0[:, :2]):  # nobody moved: nothing to cut
            group.settle()
            continue
        first, n = offsets[id(group)], len(group.entities)
        # this group's discs first, then everybody else's
        pick = np.r_[first:first + n, 0:first, first + n:len(robots)].astype(np.int64)
        mine = slice(first, first + n)
        poses, touched, stop[mine] = cut(grid, eta0, group.plant.eta, radius[mine],
                                         (x[pick], y[pick], radius[pick], x0[pick], y0[pick],
                                          stop[pick]))
        now = {row: what if what == 'map' else robots[pick[what[1]]].name
               for row, what in touched}
        if now:
            rows = list(now)
            group.plant.hold(rows, poses[rows])
        moved = np.any(group.plant.eta[:, :2] != eta0[:, :2], axis=1).tolist()
        events = []
        for row, robot in enumerate(group.entities):
            what = now.get(row)
            if what is None and robot.touching is not None and moved[row]:
                events.append(Event(PlantEvent.CONTACT_ENDED, row, robot.touching))
                robot.touching = None
            elif what is not None and what != robot.touching:
                events.append(Event(PlantEvent.CONTACT, row, what))
                robot.touching = what
        if events:
            reports.append((group, events))
        group.settle()
    return reports


def in_wall(grid, config, eta):
    """Return why a robot of ``config`` cannot stand at eta in ``grid`` (None: it can)."""
    if grid is None or not config.collisions:
        return None
    if grid_overlaps(grid, [eta[0]], [eta[1]], config.footprint_radius())[0]:
        return (f'x={eta[0]:.3f} y={eta[1]:.3f} is in a wall of {shown(grid.name)} (a '
                f'footprint of radius {config.footprint_radius():.3f} m)')
    return None
