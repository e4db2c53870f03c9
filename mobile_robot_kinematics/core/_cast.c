/*
 * The scan cast of core/scan.py, one beam at a time: the same arithmetic in the same order as
 * its numpy path (which stays the reference and the fallback), so both give the same ranges
 * bit for bit. An extension module with nothing in it but its functions, which scan.py calls
 * through ctypes; built with -ffp-contract=off so that nothing is fused.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>

#define CORNER 1e-9
#define HIDDEN 1e-9  /* m, as scan.HIDDEN */
#define TWO_PI 6.283185307179586
#define PI 3.141592653589793
#define HALF_PI 1.5707963267948966

/* numpy's minimum and maximum: a NaN in either gives NaN */
static inline double nan_min(double a, double b)
{
    return isnan(a) ? a : (isnan(b) ? b : (a <= b ? a : b));
}

static inline double nan_max(double a, double b)
{
    return isnan(a) ? a : (isnan(b) ? b : (a >= b ? a : b));
}

/* floor to an integer, exact for |v| < 2^63 (no libm call) */
static inline int64_t floor_int(double v)
{
    int64_t i = (int64_t)v;
    return i - (v < (double)i);
}

static inline int64_t clip(int64_t v, int64_t lo, int64_t hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

/* t_in, t_out of the ray o + t d through the slab [0, size] */
static inline void entry(double o, double d, double size, double *t_in, double *t_out)
{
    if (d == 0.0) {
        int inside = o >= 0.0 && o <= size;
        *t_in = inside ? -INFINITY : INFINITY;
        *t_out = inside ? INFINITY : -INFINITY;
        return;
    }
    double a = (0.0 - o) / d, b = (size - o) / d;
    *t_in = nan_min(a, b);
    *t_out = nan_max(a, b);
}

/* one beam under way: its origin and direction in padded cells, its square and where it ends */
typedef struct {
    double x, y, dx, dy, inv_x, inv_y, bx, by, end;
    int64_t sx, sy, col, row, i;
} beam_t;

typedef struct {
    const uint8_t *clearance;
    int64_t pad, stride, width, height;
    double limit;
    double *hit;
} grid_t;

/* start beam i: 0 when it ends where it starts (hit[i] written), 1 when it must be traced */
static inline int beam_start(beam_t *b, int64_t i, double ox, double oy, double dx, double dy,
                             const grid_t *g)
{
    double xi, xo, yi, yo;
    g->hit[i] = INFINITY;
    entry(ox, dx, (double)g->width, &xi, &xo);
    entry(oy, dy, (double)g->height, &yi, &yo);
    double t = nan_max(nan_max(xi, yi), 0.0);
    double end = nan_min(nan_min(xo, yo), g->limit);
    if (!(t <= end))
        return 0;
    int64_t col = clip(floor_int(ox + t * dx), 0, g->width - 1) + g->pad;
    int64_t row = clip(floor_int(oy + t * dy), 0, g->height - 1) + g->pad;
    if (!g->clearance[row * g->stride + col]) {
        g->hit[i] = t;
        return 0;
    }
    b->x = ox + (double)g->pad;
    b->y = oy + (double)g->pad;
    b->dx = dx;
    b->dy = dy;
    b->sx = dx >= 0.0 ? 1 : -1;
    b->sy = dy >= 0.0 ? 1 : -1;
    b->inv_x = dx != 0.0 ? 1.0 / dx : INFINITY;
    b->inv_y = dy != 0.0 ? 1.0 / dy : INFINITY;
    b->bx = b->x - 0.5 * (double)(1 - b->sx);
    b->by = b->y - 0.5 * (double)(1 - b->sy);
    b->end = end;
    b->col = col;
    b->row = row;
    b->i = i;
    return 1;
}

/* cross the free square around the beam's cell: 0 when the beam has ended (hit written) */
static inline int beam_step(beam_t *b, const grid_t *g)
{
    const uint8_t *clearance = g->clearance;
    int64_t col = b->col, row = b->row, stride = g->stride;
    int64_t k = clearance[row * stride + col];
    int64_t kx = b->sx * k, ky = b->sy * k;
    double tx = ((double)(col + kx) - b->bx) * b->inv_x;
    double ty = ((double)(row + ky) - b->by) * b->inv_y;
    double tn = nan_min(tx, ty);
    if (!(tn <= b->end))
        return 0;
    int corner = fabs(tx - ty) <= CORNER;
    int64_t reach = k - 1;
    int64_t c_in = clip(floor_int(b->x + tn * b->dx), col - reach, col + reach);
    int64_t r_in = clip(floor_int(b->y + tn * b->dy), row - reach, row + reach);
    col = (tx < ty || corner) ? col + kx : c_in;
    row = (ty < tx || corner) ? row + ky : r_in;
    int64_t index = row * stride + col;
    int hits = !clearance[index];
    if (corner)
        hits |= !clearance[index - b->sy * stride] | !clearance[index - b->sx];
    if (hits) {
        g->hit[b->i] = tn;
        return 0;
    }
    b->col = col;
    b->row = row;
    return col >= g->pad && col < g->width + g->pad && row >= g->pad && row < g->height + g->pad;
}

#define LANES 8  /* beams traced side by side: their steps' latencies overlap */

/* start the next beam that needs tracing in lane b (from *next on): 0 when none is left */
static inline int beam_next(beam_t *b, int64_t *next, int64_t n, const double *ox,
                            const double *oy, const double *dx, const double *dy,
                            const grid_t *g)
{
    while (*next < n) {
        int64_t i = (*next)++;
        if (beam_start(b, i, ox[i], oy[i], dx[i], dy[i], g))
            return 1;
    }
    return 0;
}

/*
 * hit[i]: the distance in cells from (ox, oy)[i] along (dx, dy)[i] to the first occupied cell
 * entered, inf when none by limit. clearance: the padded flat grid of scan._kernel_grid, each
 * cell's Chebyshev clearance (0: occupied; pad cells of free space around the width x height
 * map, rows of stride), one byte a cell so that a large map stays in the cache.
 */
void mrk_trace(int64_t n, const double *ox, const double *oy, const double *dx,
               const double *dy, double limit, const uint8_t *clearance, int64_t pad,
               int64_t stride, int64_t width, int64_t height, double *hit)
{
    grid_t g = {clearance, pad, stride, width, height, limit, hit};
    beam_t lane[LANES];
    int busy[LANES];
    int64_t next = 0;
    int running = 0;
    for (int l = 0; l < LANES; l++) {
        busy[l] = beam_next(&lane[l], &next, n, ox, oy, dx, dy, &g);
        running += busy[l];
    }
    while (running) {
        for (int l = 0; l < LANES; l++) {
            if (!busy[l] || beam_step(&lane[l], &g))
                continue;
            busy[l] = beam_next(&lane[l], &next, n, ox, oy, dx, dy, &g);
            running -= !busy[l];
        }
    }
}

/* atan on [0, 1]: Abramowitz and Stegun 4.4.49, within 1e-5 rad */
static inline double atan_unit(double z)
{
    double z2 = z * z;
    double inner = -0.0851330 + z2 * 0.0208351;
    return z * (0.9998660 + z2 * (-0.3302995 + z2 * (0.1801410 + z2 * inner)));
}

/* scan._bearing: atan2(y, x) within 1e-5 rad, in [0, 2 pi) after subtracting base */
static inline double bearing_from(double y, double x, double base)
{
    double ax = fabs(x), ay = fabs(y);
    int wide = ax >= ay;
    double a = atan_unit((wide ? ay : ax) / (wide ? ax : ay));
    a = wide ? a : HALF_PI - a;
    a = x < 0.0 ? PI - a : a;
    a = y < 0.0 ? -a : a;
    double b = a - base;
    b = b < 0.0 ? b + TWO_PI : b;
    return b < 0.0 ? b + TWO_PI : b;
}

/* the distance along (dx, dy) from (x, y) to the boundary of the polygon of e vertices */
static double ray_polygon(double x, double y, double dx, double dy, const double *v, int64_t e)
{
    double best = INFINITY;
    for (int64_t j = 0; j < e; j++) {
        const double *a = v + 2 * j, *b = v + 2 * ((j + 1) % e);
        double ex = b[0] - a[0], ey = b[1] - a[1];
        double wx = a[0] - x, wy = a[1] - y;
        double den = dx * ey - dy * ex;
        double t = (wx * ey - wy * ex) / den;
        double s = (wx * dy - wy * dx) / den;
        if (den == 0.0 || !(s >= 0.0) || !(s <= 1.0) || !(t >= 0.0))
            continue;
        best = t < best ? t : best;
    }
    return best;
}

/*
 * Lower ranges (r x count) to where each scan's beams first meet another body: scan.cast_bodies
 * for every pair at once. base: each scan's first beam angle in [0, 2 pi); reach: its longest
 * range; per_beam: 1 / the beams' spacing; error: what the bearing may be off by, added
 * either side of a body's window; cos_h, sin_h (r) and cos_b, sin_b (count): the headings'
 * and the beams' sines, whose rotation is each beam's world direction; polygons (c x e x 2,
 * NaN rows for discs) or NULL.
 */
void mrk_bodies(int64_t r, const double *x, const double *y, const double *base,
                const double *reach, int64_t count, double per_beam, double error,
                const double *cos_h, const double *sin_h, const double *cos_b,
                const double *sin_b, double *ranges, int64_t c,
                const double *cx, const double *cy, const double *radius, const int64_t *own,
                int64_t e, const double *polygons)
{
    for (int64_t a = 0; a < r; a++) {
        double *row = ranges + a * count;
        double ch = cos_h[a], sh = sin_h[a];
        for (int64_t b = 0; b < c; b++) {
            if (b == own[a])
                continue;
            double px = cx[b] - x[a], py = cy[b] - y[a];
            double d2 = px * px + py * py;
            double grown = reach[a] + radius[b], r2 = radius[b] * radius[b];
            if (!(d2 < grown * grown) || !(d2 > r2))
                continue;
            double half = radius[b] / sqrt(d2 - r2);  /* tan(asin(r / d)): at least asin */
            half = half < PI ? half : PI;
            double bearing = bearing_from(py, px, base[a]);
            const double *shape = polygons && !isnan(polygons[b * e * 2]) ?
                polygons + b * e * 2 : 0;
            int64_t lo_t[3], hi_t[3];
            for (int turn = -1; turn <= 1; turn++) {
                double centre = bearing + turn * TWO_PI;
                int64_t lo = -floor_int(-((centre - half - error) * per_beam));
                int64_t hi = floor_int((centre + half + error) * per_beam);
                lo_t[turn + 1] = lo < 0 ? 0 : lo;
                hi_t[turn + 1] = hi > count - 1 ? count - 1 : hi;
            }
            if (lo_t[0] > hi_t[0] && lo_t[2] > hi_t[2]) {
                /* hidden: every beam that could reach the body ends before its nearest point */
                double longest = 0.0;
                for (int64_t k = lo_t[1]; k <= hi_t[1]; k++)
                    longest = row[k] > longest ? row[k] : longest;
                double nearest = longest + radius[b] + HIDDEN;
                if (nearest * nearest <= d2)
                    continue;
            }
            for (int turn = 0; turn < 3; turn++) {
                int64_t lo = lo_t[turn], hi = hi_t[turn];
                for (int64_t k = lo; k <= hi; k++) {
                    double dx = ch * cos_b[k] - sh * sin_b[k], dy = sh * cos_b[k] + ch * sin_b[k];
                    double t;
                    if (shape) {
                        t = ray_polygon(x[a], y[a], dx, dy, shape, e);
                    } else {
                        double along = dx * px + dy * py;
                        double half2 = r2 - (px * px + py * py - along * along);
                        t = (half2 >= 0.0 && along > 0.0) ? along - sqrt(fabs(half2)) : INFINITY;
                    }
                    if (isfinite(t) && t < row[k])
                        row[k] = t;
                }
            }
        }
    }
}

static struct PyModuleDef cast_module = {
    PyModuleDef_HEAD_INIT, "_cast",
    "The scan cast's C kernel: mrk_trace and mrk_bodies, called through ctypes (core/scan.py).",
    -1, NULL, NULL, NULL, NULL, NULL
};

PyMODINIT_FUNC PyInit__cast(void)
{
    return PyModule_Create(&cast_module);
}
