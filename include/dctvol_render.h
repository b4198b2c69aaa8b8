/*
 * dctvol_render.h - volume rendering straight from a .dcv file, one
 * macro-block at a time, into a caller-owned accumulation buffer (Yeo and
 * Liu, Sections II and IV-VIII; classification and shading as Levoy 1988).
 *
 * The renderer's state is a complete type of fixed size that the caller
 * places; it never allocates. A frame is:
 *
 *     dctvol_render_init(&r, &info, &camera, &tf, &opts);   validate, precompute
 *     dctvol_tile_clear(&tile);                               once per tile
 *     dctvol_render(&r, &dec, &tile);                         every macro-block, front to back
 *     dctvol_render_finish(&r, &tile, rgba8, stride);         to 8-bit RGBA
 *
 * or dctvol_render_mb() for one macro-block at a time, in the order that
 * dctvol_render_order_at() gives. The same ray-segment code renders an
 * uncompressed raw volume through dctvol_render_raw() ("original").
 *
 * Geometry. Voxel (x, y, z) sits at world position (x sx, y sy, z sz), s the
 * voxel spacing. Parallel projection. With azimuth = elevation = roll = 0
 * the view direction is +y, image right is +x and image up is +z; azimuth
 * turns the camera about the world z axis, elevation tilts it towards +z,
 * roll turns the image about the view direction (all in degrees, applied in
 * that order). The volume's centre projects to the image centre plus pan;
 * at zoom 1 the bounding sphere of the volume spans min(width, height).
 * Samples lie at t_k = k * dt along every ray, t measured along the view
 * direction from the plane through the volume centre, so they are global
 * to the ray: each is taken in exactly one macro-block, the one owning the
 * cell it falls in (eqs. 13-14).
 *
 * Classification (eq. 1): a voxel of value v has opacity
 *     alpha = g(v) * min(1, |grad v| / gradient_full)   (weighting on)
 *     alpha = g(v)                                        (weighting off)
 * with grad v by central differences (eq. 2, one-sided at the volume's
 * faces) in value units per world unit, and g the piecewise-linear opacity
 * map, given per unit of path length (the smallest voxel spacing); it is
 * corrected to the sample spacing: 1 - (1 - alpha)^(dt / unit). Colour is
 * the colour map at v, times ambient + diffuse max(0, n.l) summed over the
 * lights, plus specular max(0, n.h)^shininess (Blinn-Phong, n = -grad/|grad|),
 * or the colour map alone without shading. Samples interpolate opacity and
 * opacity-weighted colour trilinearly from the cell's 8 voxels, and are
 * composited front to back (eqs. 4-5).
 *
 * Accumulation buffer: premultiplied RGBA, uint16_t per channel, 65535 =
 * 1.0, rows of stride pixels; any sub-rectangle (tile) of the image.
 */
#ifndef DCTVOL_RENDER_H
#define DCTVOL_RENDER_H

#include <stddef.h>
#include <stdint.h>

#include "dctvol.h"

#ifdef __cplusplus
extern "C" {
#endif

#define DCTVOL_TF_MAX 32          /* points of each piecewise-linear map */
#define DCTVOL_MAX_LIGHTS 4
#define DCTVOL_MAX_IMAGE 16384    /* largest image edge */

#define DCTVOL_MODE_COMPOSITE 0   /* emission-absorption, front to back */
#define DCTVOL_MODE_MIP 1         /* maximum intensity projection */

#define DCTVOL_PATH_FLOAT 0       /* floating-point ray segments */
#define DCTVOL_PATH_FIXED 1       /* integer-only ray segments and classification */

typedef struct dctvol_camera {
    float azimuth, elevation, roll; /* degrees; used when use_matrix is 0 */
    int use_matrix;                 /* 1: the rows of matrix are image right, image up
                                     * and view direction, in world axes (orthonormal) */
    float matrix[9];
    uint32_t width, height;         /* the whole image, 1..DCTVOL_MAX_IMAGE */
    float zoom;                     /* 0 means 1 */
    float pan[2];                   /* pixels, x right, y down */
    float step;                     /* dt in units of the smallest spacing; 0 means 0.5 */
} dctvol_camera;

typedef struct dctvol_alpha_point {
    float value; /* voxel value, in the file's units */
    float alpha; /* opacity per unit length, 0..1 */
} dctvol_alpha_point;

typedef struct dctvol_color_point {
    float value;
    float rgb[3]; /* 0..1 */
} dctvol_color_point;

typedef struct dctvol_transfer {
    unsigned mode;                          /* DCTVOL_MODE_COMPOSITE or _MIP */
    unsigned nalpha;                        /* 1..DCTVOL_TF_MAX, values strictly increasing; */
    dctvol_alpha_point alpha[DCTVOL_TF_MAX];/* constant beyond the first and last point */
    unsigned ncolor;                        /* 1..DCTVOL_TF_MAX, values strictly increasing */
    dctvol_color_point color[DCTVOL_TF_MAX];
    int gradient_weight;                    /* eq. 1 on (1) or off (0) */
    float gradient_full;                    /* |grad| of full weight; 0 = (vmax - vmin) / 8 */
    int shading;                            /* 1: Blinn-Phong, 0: none */
    float ambient, diffuse, specular, shininess;
    unsigned nlights;                       /* 0 = one light from the viewer */
    float light[DCTVOL_MAX_LIGHTS][3];      /* directions towards the lights, view space:
                                             * x right, y up, z towards the viewer */
    float mip_window[2];                    /* MIP: values shown black..white; 0, 0 = value range */
} dctvol_transfer;

typedef struct dctvol_render_opts {
    unsigned path;            /* DCTVOL_PATH_FLOAT (0) or DCTVOL_PATH_FIXED */
    float termination;        /* early ray termination opacity; 0 = 0.95; >= 1 = never */
    int dc_approx;            /* 1: the (n, sd) DC approximation of Sections VII, VIII.C */
    unsigned dc_n;            /* last non-zero zigzag index <= dc_n ... */
    float dc_sd;              /* ... and standard deviation (eq. 18) <= dc_sd: use the mean */
    int no_skip;              /* 1: no exact skipping (for tests and measurements) */
} dctvol_render_opts;

/* A tile of the image and its accumulation buffer (the caller's memory). */
typedef struct dctvol_tile {
    uint32_t x0, y0;          /* top-left pixel of the tile in the image */
    uint32_t width, height;
    size_t stride;            /* pixels per row of rgba; 0 = width */
    uint16_t *rgba;           /* premultiplied RGBA, 4 x uint16 per pixel */
} dctvol_tile;

/* What a frame did (counters add up over the frame; reset by init). */
typedef struct dctvol_render_stats {
    uint32_t mb_total;        /* macro-blocks in the volume */
    uint32_t mb_rendered;     /* read, decoded and ray-traced */
    uint32_t mb_skipped;      /* not read: its [vmin, vmax] is fully transparent */
    uint32_t mb_culled;       /* not read: outside the tile, or every pixel terminated */
    uint64_t blocks_idct;     /* 8^3 blocks inverse transformed */
    uint64_t blocks_dc;       /* 8^3 blocks DC-approximated (their mean) */
    uint64_t blocks_skipped;  /* 8^3 blocks not transformed: provably transparent */
    uint64_t samples;         /* ray samples composited */
    uint64_t bytes_read;      /* from the source */
} dctvol_render_stats;

/* Renderer state: private fields, here so that it has a fixed size. */
typedef struct dctvol_renderer {
    /* private: */
    uint32_t magic;
    uint32_t dims[3];
    unsigned type, bits, mode, path;
    int32_t vmin, vmax;
    uint32_t mb_count[3];
    dctvol_render_opts opts;
    dctvol_render_stats stats;
    /* view, float */
    float rot[9];             /* rows: right, up, dir (world) */
    float spacing[3];
    float center[3];          /* world */
    float scale;              /* pixels per world unit */
    float pan[2];
    float dt;                 /* world units */
    uint32_t width, height;
    int order_sign[3], order_axes[3];
    /* classification, float */
    dctvol_transfer tf;
    float alpha_unit, gfull;
    float lights[DCTVOL_MAX_LIGHTS][3], halfv[DCTVOL_MAX_LIGHTS][3];
    /* fixed-point view and classification */
    int32_t fx[64];           /* private to render_fixed.c */
    /* one macro-block */
    dctvol_mb_info mb;
    dctvol_block_stats bstats[DCTVOL_MB_BLOCKS];
    uint8_t bact[DCTVOL_MB_BLOCKS];
    uint16_t vox[DCTVOL_MB_VOXELS];         /* value - vmin */
    uint16_t alpha[DCTVOL_MB_VOXELS];       /* corrected opacity, 65535 = 1 */
    uint8_t rgb[DCTVOL_MB_VOXELS][3];       /* shaded colour, not premultiplied */
} dctvol_renderer;

/*
 * Check and precompute a frame: info from dctvol_decoder_info (or
 * dctvol_raw_info), camera, transfer function, options (NULL = defaults).
 * Errors: DCTVOL_E_ARG for a bad camera (zero or too large size, NaN, zero
 * zoom or step, non-orthonormal matrix), DCTVOL_E_TF for a transfer
 * function with unsorted, non-finite or out-of-range points.
 */
int dctvol_render_init(dctvol_renderer *r, const dctvol_info *info, const dctvol_camera *cam,
                       const dctvol_transfer *tf, const dctvol_render_opts *opts);

/* The k-th macro-block (file number) in front-to-back order for the view,
 * k < mb_total; independent of the data (Section V). */
uint32_t dctvol_render_order_at(const dctvol_renderer *r, uint32_t k);

/* Set a tile's accumulation buffer to transparent black. */
int dctvol_tile_clear(dctvol_tile *t);

/* Render one macro-block of dec into the tile. Call in the order of
 * dctvol_render_order_at (each at most once a frame). */
int dctvol_render_mb(dctvol_renderer *r, dctvol_decoder *dec, uint32_t mb, dctvol_tile *tile);

/* All macro-blocks in order. */
int dctvol_render(dctvol_renderer *r, dctvol_decoder *dec, dctvol_tile *tile);

/* An uncompressed volume: dims x voxels of type, little-endian, x fastest,
 * at offset in src ("original" rendering). */
typedef struct dctvol_raw_volume {
    dctvol_source src;
    uint64_t offset;
    uint32_t dims[3];
    unsigned type, bits;
    float spacing[3];
} dctvol_raw_volume;

/* A dctvol_info describing a raw volume (dims, type, bits, spacing, ranges,
 * macro-block grid), for dctvol_render_init. */
int dctvol_raw_info(const dctvol_raw_volume *v, dctvol_info *info);

/* Render one macro-block / all of a raw volume, with the same code. */
int dctvol_render_mb_raw(dctvol_renderer *r, const dctvol_raw_volume *v, uint32_t mb, dctvol_tile *tile);
int dctvol_render_raw(dctvol_renderer *r, const dctvol_raw_volume *v, dctvol_tile *tile);

/* The tile as 8-bit RGBA, rows of stride bytes: the image composited over
 * black (colour premultiplied) and its coverage as alpha. MIP tiles give
 * grey levels with alpha 255 where a ray met the volume. docs/RENDER.md
 * fixes every rule of the rendering. */
int dctvol_render_finish(const dctvol_renderer *r, const dctvol_tile *tile, uint8_t *rgba8, size_t stride);

/* Counters of the frame so far. */
int dctvol_render_get_stats(const dctvol_renderer *r, dctvol_render_stats *out);

#ifdef __cplusplus
}
#endif

#endif /* DCTVOL_RENDER_H */
