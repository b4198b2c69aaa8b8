/*
 * phantom.c - the built-in test volumes: a 3D Shepp-Logan head phantom
 * (dctvol_phantom_read_slices) and a CT-like head (dctvol_ct_phantom_read_
 * slices, described with its table further down).
 *
 * Ten ellipsoids with additive densities. The 2D ellipses are those of Shepp
 * and Logan (IEEE Trans. Nucl. Sci. 21, 1974) as listed by Kak and Slaney,
 * "Principles of Computerized Tomographic Imaging" (IEEE Press, 1988),
 * Table 3.1; their 3D extension (third semi-axis c, centre z0 and Euler
 * angles) and the higher-contrast densities of Toft ("The Radon Transform:
 * Theory and Implementation", 1996, pp. 199-200) are as commonly tabulated
 * in M. Schabel's "3D Shepp-Logan phantom" (phantom3d.m, MATLAB Central
 * File Exchange 9416, 'Modified Shepp-Logan'). The "modified" densities are
 * used because the original ones (brain 0.02 above water) leave the inner
 * structures below one grey level at 8 bits.
 *
 * Geometry: the phantom fills the normalized cube [-1, 1]^3 mapped onto the
 * volume axis by axis (so it is stretched to the box's aspect). Voxel (i,j,k)
 * is sampled at its centre, x = (2i+1-X)/X, y = -(2j+1-Y)/Y (y points up, so
 * that a z slice written with row 0 on top shows the head upright),
 * z = (2k+1-Z)/Z. Each coordinate is computed from an exact integer
 * numerator, so the sampling grid is exactly symmetric about 0: the phantom
 * is mirror-symmetric in x wherever only the centred, unrotated ellipsoids
 * reach (|z| > 0.28).
 *
 * A point p is inside ellipsoid e when q = R (p - centre) satisfies
 * (qx/a)^2 + (qy/b)^2 + (qz/c)^2 <= 1, R being the z-x-z Euler rotation
 * (phi, theta, psi) of the table (the rotation is about the ellipsoid's own
 * centre; phantom3d.m subtracts the centre after rotating, which only moves
 * the two rotated ellipsoids slightly).
 *
 * Density to voxel: the summed density d, clamped to [0, 1], becomes
 * round(d * (2^bits - 1)), halves rounded up: background and the
 * ventricles 0, the skull 2^bits - 1, brain 0.2 and the other structures
 * (ellipsoid 5, the small "tumours") 0.3 of full scale. For
 * DCTVOL_I16 the result is offset by -2^(bits-1) so the whole signed range
 * is used (background at the bottom, as air is in CT numbers).
 *
 * Deterministic: a given context and slice range always give the same
 * voxels. Across IEEE-754 hosts only libm's sin/cos of the two rotated
 * ellipsoids may differ in the last bit, which changes no sample that is not
 * within about 1e-16 of their surfaces. No heap, no writable static data.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "dctvol.h"

#define NELL 10
#define DEG_TO_RAD 0.017453292519943295 /* pi / 180 */

/* A, a, b, c, x0, y0, z0, phi, theta, psi (angles in degrees). The densities
 * A are all multiples of 0.1 and are summed as integer tenths, so that the
 * grey levels are exact (0.3 of 4095 is 1228.5, rounded up to 1229). */
static const double ellipsoids[NELL][10] = {
    {1.0, 0.6900, 0.920, 0.810, 0.00, 0.0000, 0.00, 0.0, 0.0, 0.0},    /* skull */
    {-0.8, 0.6624, 0.874, 0.780, 0.00, -0.0184, 0.00, 0.0, 0.0, 0.0},  /* brain */
    {-0.2, 0.1100, 0.310, 0.220, 0.22, 0.0000, 0.00, -18.0, 0.0, 10.0}, /* ventricles */
    {-0.2, 0.1600, 0.410, 0.280, -0.22, 0.0000, 0.00, 18.0, 0.0, 10.0},
    {0.1, 0.2100, 0.250, 0.410, 0.00, 0.3500, -0.15, 0.0, 0.0, 0.0},
    {0.1, 0.0460, 0.046, 0.050, 0.00, 0.1000, 0.25, 0.0, 0.0, 0.0},
    {0.1, 0.0460, 0.046, 0.050, 0.00, -0.1000, 0.25, 0.0, 0.0, 0.0},
    {0.1, 0.0460, 0.023, 0.050, -0.08, -0.6050, 0.00, 0.0, 0.0, 0.0}, /* tumours */
    {0.1, 0.0230, 0.023, 0.020, 0.00, -0.6060, 0.00, 0.0, 0.0, 0.0},
    {0.1, 0.0230, 0.046, 0.020, 0.06, -0.6050, 0.00, 0.0, 0.0, 0.0},
};

/* One ellipsoid prepared for sampling: q = R (p - c), scaled by 1/axes. */
typedef struct ell {
    int dens;            /* tenths */
    double m[3][3];     /* rows of R divided by the semi-axes */
    double c[3];
    double ext_y, ext_z; /* half extent of the ellipsoid along world y, z */
} ell;

static void prepare(ell *e, const double t[10])
{
    double cphi = cos(t[7] * DEG_TO_RAD), sphi = sin(t[7] * DEG_TO_RAD);
    double cth = cos(t[8] * DEG_TO_RAD), sth = sin(t[8] * DEG_TO_RAD);
    double cpsi = cos(t[9] * DEG_TO_RAD), spsi = sin(t[9] * DEG_TO_RAD);
    double r[3][3];
    int k;

    /* z-x-z Euler rotation, world to ellipsoid frame. */
    r[0][0] = cpsi * cphi - cth * sphi * spsi;
    r[0][1] = cpsi * sphi + cth * cphi * spsi;
    r[0][2] = spsi * sth;
    r[1][0] = -spsi * cphi - cth * sphi * cpsi;
    r[1][1] = -spsi * sphi + cth * cphi * cpsi;
    r[1][2] = cpsi * sth;
    r[2][0] = sth * sphi;
    r[2][1] = -sth * cphi;
    r[2][2] = cth;

    e->dens = (int)(t[0] * 10.0 + (t[0] < 0 ? -0.5 : 0.5));
    for (k = 0; k < 3; k++) {
        e->m[k][0] = r[k][0] / t[1 + k];
        e->m[k][1] = r[k][1] / t[1 + k];
        e->m[k][2] = r[k][2] / t[1 + k];
        e->c[k] = t[4 + k];
    }
    /* World extent along axis w: sqrt(sum_k (axis_k * R[k][w])^2), widened a
     * little so that rounding never culls a sample that is inside. */
    e->ext_y = 1e-9 + sqrt(t[1] * t[1] * r[0][1] * r[0][1] + t[2] * t[2] * r[1][1] * r[1][1] +
                    t[3] * t[3] * r[2][1] * r[2][1]);
    e->ext_z = 1e-9 + sqrt(t[1] * t[1] * r[0][2] * r[0][2] + t[2] * t[2] * r[1][2] * r[1][2] +
                    t[3] * t[3] * r[2][2] * r[2][2]);
}

static int inside(const ell *e, double x, double y, double z)
{
    double dx = x - e->c[0], dy = y - e->c[1], dz = z - e->c[2];
    double u = e->m[0][0] * dx + e->m[0][1] * dy + e->m[0][2] * dz;
    double v = e->m[1][0] * dx + e->m[1][1] * dy + e->m[1][2] * dz;
    double w = e->m[2][0] * dx + e->m[2][1] * dy + e->m[2][2] * dz;
    return u * u + v * v + w * w <= 1.0;
}

/* The checks both phantoms make of their context and a request for slices
 * z..z+nz-1: 0 with the depth used in *bits, or DCTVOL_E_ARG. */
static int check_request(const uint32_t dims[3], unsigned type, unsigned bits_in, uint32_t z,
                         uint32_t nz, unsigned *bits)
{
    unsigned tbits;
    if (type == DCTVOL_U8)
        tbits = 8;
    else if (type == DCTVOL_U16 || type == DCTVOL_I16)
        tbits = 16;
    else
        return DCTVOL_E_ARG;
    *bits = bits_in ? bits_in : tbits;
    if (*bits > tbits)
        return DCTVOL_E_ARG;
    if (dims[0] == 0 || dims[1] == 0 || dims[2] == 0 || dims[0] > DCTVOL_MAX_DIM ||
        dims[1] > DCTVOL_MAX_DIM || dims[2] > DCTVOL_MAX_DIM)
        return DCTVOL_E_ARG;
    if (nz == 0)
        return 0;
    if (z >= dims[2] || nz > dims[2] - z)
        return DCTVOL_E_ARG;
    /* The caller's buffer holds nz*X*Y voxels; that count must be a size_t. */
    if ((uint64_t)dims[0] * dims[1] > (uint64_t)SIZE_MAX / nz)
        return DCTVOL_E_ARG;
    return 0;
}

/* Store voxel n of a slice buffer of the given type (v already in range). */
static void put_voxel(void *dst, size_t n, unsigned type, int32_t v)
{
    if (type == DCTVOL_U8)
        ((uint8_t *)dst)[n] = (uint8_t)v;
    else if (type == DCTVOL_U16)
        ((uint16_t *)dst)[n] = (uint16_t)v;
    else
        ((int16_t *)dst)[n] = (int16_t)v;
}

int dctvol_phantom_read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    const dctvol_phantom *ph = (const dctvol_phantom *)ctx;
    ell e[NELL];
    unsigned bits;
    uint32_t X, Y, Z, i, j, k;
    int64_t full;
    int32_t offset;
    size_t n = 0;
    int err;

    if (ph == NULL || dst == NULL)
        return DCTVOL_E_ARG;
    if ((err = check_request(ph->dims, ph->type, ph->bits, z, nz, &bits)) != 0 || nz == 0)
        return err;
    X = ph->dims[0];
    Y = ph->dims[1];
    Z = ph->dims[2];

    for (i = 0; i < NELL; i++)
        prepare(&e[i], ellipsoids[i]);
    full = (int64_t)((1u << bits) - 1u);
    offset = ph->type == DCTVOL_I16 ? -(int32_t)(1u << (bits - 1)) : 0;

    for (k = z; k < z + nz; k++) {
        double zc = ((double)(2 * (int64_t)k + 1) - Z) / Z;
        int live_z[NELL];
        for (i = 0; i < NELL; i++)
            live_z[i] = fabs(zc - e[i].c[2]) <= e[i].ext_z;
        for (j = 0; j < Y; j++) {
            double yc = -(((double)(2 * (int64_t)j + 1) - Y) / Y);
            int live[NELL], any = 0;
            for (i = 0; i < NELL; i++) {
                live[i] = live_z[i] && fabs(yc - e[i].c[1]) <= e[i].ext_y;
                any |= live[i];
            }
            for (i = 0; i < X; i++, n++) {
                double xc = ((double)(2 * (int64_t)i + 1) - X) / X;
                int d = 0;
                int32_t v;
                unsigned m;
                if (any) {
                    for (m = 0; m < NELL; m++)
                        if (live[m] && inside(&e[m], xc, yc, zc))
                            d += e[m].dens;
                }
                if (d < 0)
                    d = 0;
                if (d > 10)
                    d = 10;
                /* round(d/10 * full), halves up */
                v = (int32_t)((2 * d * full + 10) / 20) + offset;
                put_voxel(dst, n, ph->type, v);
            }
        }
    }
    return 0;
}

/* ---- the CT-like phantom ------------------------------------------------------ */

/*
 * A head in Hounsfield units, on the same sampling grid as the Shepp-Logan
 * phantom (the normalized cube [-1, 1]^3 stretched to the box, voxel centres
 * at x = (2i+1-X)/X, y = -(2j+1-Y)/Y, z = (2k+1-Z)/Z). Objects are axis
 * aligned; a point takes the value of the first object of the table that
 * contains it, air (-1000 HU) if none does. An ellipsoid with centre c and
 * semi-axes s contains p when sum_w ((p_w - c_w) / s_w)^2 <= 1; a cylinder
 * along axis w when that sum over the two other axes is <= 1 and
 * |p_w - c_w| <= s_w. The nested ellipsoids come last, innermost first, so
 * each is a shell around the next: skin 0.02 thick, fat 0.04, skull 0.06.
 *
 * Voxel value: v = clamp(HU + n + 1024, 0, 4095), n the noise, scaled to
 * round(v * (2^bits - 1) / 4095), halves up (exactly HU + n + 1024 at 12
 * bits), and offset by -2^(bits-1) for DCTVOL_I16. The noise n is uniform
 * in [-A, A] (A = the context's noise): hash(i, j, k, seed) mod (2A + 1)
 * minus A, the hash being the "lowbias32" integer mixer (C. Wellons) of
 * mix(j ^ mix(k + mix(seed))) + i * 0x9e3779b9.
 */
enum { CT_ELLIPSOID = -1, CT_ALONG_X = 0, CT_ALONG_Y = 1, CT_ALONG_Z = 2 };

typedef struct ct_object {
    int axis;      /* CT_ELLIPSOID or the cylinder's axis */
    int hu;
    double c[3], s[3];
} ct_object;

#define CT_AIR (-1000)
#define CT_NOBJ 13
static const ct_object ct_objects[CT_NOBJ] = {
    {CT_ALONG_X, 250, {0.0, -0.30, -0.75}, {0.23, 0.040, 0.040}},   /* marrow of the rod */
    {CT_ALONG_X, 1400, {0.0, -0.30, -0.75}, {0.25, 0.070, 0.070}},  /* bone rod */
    {CT_ALONG_Z, 350, {-0.30, -0.35, -0.30}, {0.035, 0.035, 0.50}}, /* vessels */
    {CT_ALONG_Z, 350, {0.30, -0.35, -0.30}, {0.035, 0.035, 0.50}},
    {CT_ALONG_Y, 300, {0.0, 0.10, 0.45}, {0.025, 0.50, 0.025}},
    {CT_ELLIPSOID, 150, {0.35, -0.20, 0.25}, {0.08, 0.08, 0.08}},   /* lesion */
    {CT_ELLIPSOID, 8, {-0.12, 0.10, 0.05}, {0.07, 0.20, 0.25}},     /* ventricles */
    {CT_ELLIPSOID, 8, {0.12, 0.10, 0.05}, {0.07, 0.20, 0.25}},
    {CT_ELLIPSOID, 28, {0, 0, 0}, {0.60, 0.62, 0.64}},              /* white matter */
    {CT_ELLIPSOID, 40, {0, 0, 0}, {0.78, 0.80, 0.82}},              /* grey matter */
    {CT_ELLIPSOID, 1100, {0, 0, 0}, {0.84, 0.86, 0.88}},            /* skull */
    {CT_ELLIPSOID, -90, {0, 0, 0}, {0.88, 0.90, 0.92}},             /* fat */
    {CT_ELLIPSOID, 40, {0, 0, 0}, {0.90, 0.92, 0.94}},              /* skin */
};

static uint32_t mix32(uint32_t h)
{
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return h;
}

static double sq(double v)
{
    return v * v;
}

int dctvol_ct_phantom_read_slices(void *ctx, uint32_t z, uint32_t nz, void *dst)
{
    const dctvol_ct_phantom *ph = (const dctvol_ct_phantom *)ctx;
    unsigned bits, m;
    uint32_t X, Y, Z, i, j, k, hs, span;
    int64_t full;
    int32_t offset, amp;
    size_t n = 0;
    int err;

    if (ph == NULL || dst == NULL)
        return DCTVOL_E_ARG;
    if (ph->noise > 4095)
        return DCTVOL_E_ARG;
    if ((err = check_request(ph->dims, ph->type, ph->bits, z, nz, &bits)) != 0 || nz == 0)
        return err;
    X = ph->dims[0];
    Y = ph->dims[1];
    Z = ph->dims[2];
    full = (int64_t)((1u << bits) - 1u);
    offset = ph->type == DCTVOL_I16 ? -(int32_t)(1u << (bits - 1)) : 0;
    amp = ph->noise == 0 ? DCTVOL_CT_NOISE : ph->noise < 0 ? 0 : ph->noise;
    span = 2u * (uint32_t)amp + 1u;
    hs = mix32(ph->seed);

    for (k = z; k < z + nz; k++) {
        double zc = ((double)(2 * (int64_t)k + 1) - Z) / Z;
        uint32_t hz = mix32(k + hs);
        for (j = 0; j < Y; j++) {
            double yc = -(((double)(2 * (int64_t)j + 1) - Y) / Y);
            uint32_t hyz = mix32(j ^ hz);
            /* The part of each object's test that is the same along the row:
             * inside when (x - cx)^2 * inv[m] + t[m] <= 1. */
            double t[CT_NOBJ], inv[CT_NOBJ], cx[CT_NOBJ];
            unsigned idx[CT_NOBJ], live = 0;
            for (m = 0; m < CT_NOBJ; m++) {
                const ct_object *o = &ct_objects[m];
                double dy = sq((yc - o->c[1]) / o->s[1]), dz = sq((zc - o->c[2]) / o->s[2]);
                double tm = o->axis == CT_ELLIPSOID ? dy + dz
                          : o->axis == CT_ALONG_X ? dy + dz
                          : o->axis == CT_ALONG_Y ? (dy <= 1.0 ? dz : 2.0)
                          : (dz <= 1.0 ? dy : 2.0);
                if (tm > 1.0)
                    continue;
                idx[live] = m;
                cx[live] = o->c[0];
                inv[live] = 1.0 / (o->s[0] * o->s[0]);
                t[live] = o->axis == CT_ALONG_X ? 0.0 : tm;
                live++;
            }
            for (i = 0; i < X; i++, n++) {
                double xc = ((double)(2 * (int64_t)i + 1) - X) / X;
                int32_t hu = CT_AIR, v;
                unsigned q;
                for (q = 0; q < live; q++)
                    if (sq(xc - cx[q]) * inv[q] + t[q] <= 1.0) {
                        hu = ct_objects[idx[q]].hu;
                        break;
                    }
                if (amp > 0)
                    hu += (int32_t)(mix32(hyz + i * 0x9e3779b9u) % span) - amp;
                v = hu + 1024;
                v = v < 0 ? 0 : v > 4095 ? 4095 : v;
                v = (int32_t)((2 * v * full + 4095) / 8190) + offset;
                put_voxel(dst, n, ph->type, v);
            }
        }
    }
    return 0;
}
