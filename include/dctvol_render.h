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
 * Threads (see also the top of dctvol.h): a dctvol_renderer and a tile are
 * used by one thread at a time, and during dctvol_render_mb() /
 * dctvol_render() so is the decoder passed in; give each thread its own
 * renderer, decoder and tile buffer (or its own tiles of one image: tiles
 * that do not overlap are distinct memory). The camera, transfer function,
 * options and dctvol_info given to init are only read during init and may
 * be shared by all threads, as may a dctvol_raw_volume whose source read
 * callback is thread-safe. Nothing in the renderer points to the decoder, so
 * renderers may take turns on one decoder.
 *
 * Geometry. Voxel (x, y, z) sits at world position (x sx, y sy, z sz), s the
 * voxel spacing. Parallel projection. With azimuth = elevation = roll = 0
 * the view direction is +y, image right is +x and image up is +z; azimuth
 * turns the camera about the world z axis, elevation tilts it towards +z,
 * roll turns the image about the view direction (all in degrees, applied in
 * that order). The volume's centre projects to the image centre plus pan;
 * at zoom 1 the bounding sphere of the volume spans min(width, height).
 * Samples lie at t_k = (k + j) * dt along every ray, t measured along the
 * view direction from the plane through the volume centre, with j = 0, or
 * with jitter j in [0, 1) a fixed hash of the pixel's coordinates in the
 * image (docs/RENDER.md section 1), so they are global to the ray: each is
 * taken in exactly one macro-block, the one owning the cell it falls in
 * (eqs. 13-14). Jitter turns the moire that fixed ray starts draw on
 * smooth surfaces at coarse steps into fine noise; by default it is on
 * from step 0.75, where it measured better (docs/ACCURACY.md).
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
 * or the colour map alone without shading; two-sided lighting takes |n.l|
 * and |n.h| instead, so that a surface lit from behind is lit too. Samples interpolate opacity and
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
#define DCTVOL_RENDER_SPACING_MIN 1e-12f /* voxel spacing the renderer accepts, each axis */
#define DCTVOL_RENDER_SPACING_MAX 1e12f
#define DCTVOL_TF_SHADE_MAX 16384.0  /* |ambient|, |diffuse|, |specular|, shininess at most */
#define DCTVOL_TF_BIG 16777216.0     /* |mip_window[i]| and gradient_full at most (2^24) */
#define DCTVOL_TF_EPS (1.0 / 65536)  /* gradient_full (if not 0) and the MIP window's width at least */
#define DCTVOL_MAX_IMAGE 16384    /* largest image edge */

#define DCTVOL_MODE_COMPOSITE 0   /* emission-absorption, front to back */
#define DCTVOL_MODE_MIP 1         /* maximum intensity projection */

#define DCTVOL_PATH_FLOAT 0       /* floating-point ray segments */
#define DCTVOL_PATH_FIXED 1       /* integer-only ray segments and classification */

/* The default early ray termination opacity: the knee of PSNR against
 * samples (docs/ACCURACY.md, make eval-termination). */
#define DCTVOL_TERMINATION_DEFAULT 0.98f

#define DCTVOL_JITTER_DEFAULT 0   /* on for step >= 0.75, off below (docs/ACCURACY.md, jitter) */
/* Level of detail (dctvol_render_opts.lod; docs/RENDER.md section 8): 0 is
 * full resolution, 1..3 decode every macro-block at 1/2, 1/4, 1/8 of it
 * (dctvol_decode_mb_level) and take samples 2^level times as far apart. */
#define DCTVOL_LOD_LEVELS 4
#define DCTVOL_LOD_AUTO 4         /* the level from the footprint: voxels per pixel */
#define DCTVOL_JITTER_ON 1        /* samples at t = (k + j) dt, j in [0, 1) a hash of the pixel */
#define DCTVOL_JITTER_OFF 2       /* samples at t = k dt */

/*
 * DCTVOL_NO_FLOAT: define it to 1 (-DDCTVOL_NO_FLOAT) when compiling the
 * library AND every file that includes this header, for processors without
 * an FPU. The float path is compiled out (init then fails with
 * DCTVOL_E_ARG for DCTVOL_PATH_FLOAT), and so are the float fields of the
 * renderer state (it is smaller, so the macro must be the same everywhere).
 * The decoder and the fixed path contain no floating-point operation at
 * all: the float fields of the structs below are only read as IEEE-754
 * binary32 bit patterns (docs/EMBEDDED.md), so a caller may still fill them
 * with float constants. The fixed path uses that same integer set-up in
 * every configuration: its images are bit-identical on every host.
 */
#ifndef DCTVOL_NO_FLOAT
#define DCTVOL_NO_FLOAT 0
#endif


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
    float gradient_full;                    /* |grad| of full weight; 0 = (vmax - vmin) / 8;
                                             * else DCTVOL_TF_EPS..DCTVOL_TF_BIG */
    int shading;                            /* 1: Blinn-Phong, 0: none */
    float ambient, diffuse, specular, shininess; /* |.| <= DCTVOL_TF_SHADE_MAX, shininess >= 0 */
    unsigned nlights;                       /* 0 = one light from the viewer */
    float light[DCTVOL_MAX_LIGHTS][3];      /* directions towards the lights, view space:
                                             * x right, y up, z towards the viewer */
    float mip_window[2];                    /* MIP: values shown black..white; 0, 0 = value range;
                                             * |w| <= DCTVOL_TF_BIG, w[1] - w[0] >= DCTVOL_TF_EPS */
    int two_sided;                          /* shading: 1 lights both sides of a surface
                                             * (|n.l|, |n.h|), 0 only the side n faces */
} dctvol_transfer;

typedef struct dctvol_render_opts {
    unsigned path;            /* DCTVOL_PATH_FLOAT (0) or DCTVOL_PATH_FIXED */
    float termination;        /* early ray termination opacity; 0 = 0.98; >= 1 = never */
    int dc_approx;            /* 1: the (n, sd) DC approximation of Sections VII, VIII.C */
    unsigned dc_n;            /* last non-zero zigzag index <= dc_n ... */
    float dc_sd;              /* ... and standard deviation (eq. 18) <= dc_sd: use the mean */
    int no_skip;              /* 1: no exact skipping (for tests and measurements) */
    unsigned jitter;          /* ray starts: DCTVOL_JITTER_DEFAULT (0), _ON or _OFF */
    unsigned lod;             /* level of detail: 0 (full resolution) .. 3, or DCTVOL_LOD_AUTO */
    float lod_bias;           /* DCTVOL_LOD_AUTO: added to log2(voxels per pixel), |bias| <= 8;
                               * < 0 sharper, > 0 coarser (docs/RENDER.md section 8) */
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
    uint32_t mb_cached;       /* of mb_rendered: taken from a dctvol_mb_cache, not decoded */
    uint32_t mb_lod;          /* of mb_rendered: decoded at a level > 0 */
} dctvol_render_stats;

/*
 * Renderer state: private fields, here so that it has a fixed size (about
 * 185 KiB, most of it one macro-block's voxels: 64 KiB of values, 160 KiB of
 * opacity and colour that overlap the values, see lib/render_internal.h).
 * Nothing in it points anywhere. The caller places it (static, heap); the
 * renderer never allocates.
 */
#define DCTVOL__MAPSEG (2 * DCTVOL_TF_MAX + 1) /* segments of the map: below, between, above */
#define DCTVOL__BUCKETS 256                /* value buckets of a map's segment look-up */
#define DCTVOL__SPEC_N 1024                /* intervals of the specular power table */

/* The opacity and colour maps over voxel values u = value - vmin, as one
 * piecewise-linear map of 4 channels (opacity, r, g, b). */
typedef struct dctvol__map {
    unsigned nseg, bshift;
    int32_t start[DCTVOL__MAPSEG + 1];      /* first value of segment j; start[nseg] = INT32_MAX */
#if !DCTVOL_NO_FLOAT
    float fx[DCTVOL__MAPSEG];               /* float: y = fy + (u - fx) fs */
    float fy[DCTVOL__MAPSEG][4], fs[DCTVOL__MAPSEG][4];
#endif
    int64_t iy[DCTVOL__MAPSEG][4];          /* fixed: y = iy + (u - start) is, Q40 */
    int64_t is[DCTVOL__MAPSEG][4];
    uint8_t zero[DCTVOL__MAPSEG];           /* 1: opacity 0 on the whole segment */
    uint8_t bucket[DCTVOL__BUCKETS];        /* segment of the first value of bucket u >> bshift */
} dctvol__map;

typedef struct dctvol__rview {             /* integer view shared by both paths */
    int64_t q0[3], qx[3], qy[3], qk[3];     /* sample (px, py, k): q = q0 + (px - px0) qx +
                                             * (py - py0) qy + k qk, voxel coordinates in Q32 ... */
    int32_t q0l[3], qxl[3], qyl[3];         /* ... plus 16 more bits of q0, qx, qy */
    int32_t px0, py0;                       /* the pixel nearest the volume centre's projection */
    int64_t gx[3], gy[3];                   /* k bound per pixel step, Q16 samples */
    int64_t rq[3];                          /* floor(2^48 / |qk|), capped: brick skipping */
    int64_t fx[4], fy[4];                   /* pixel coordinates of a voxel position, Q16 */
    int64_t jq[3];                          /* jitter: qk on axes of more than one voxel, else 0 */
    int32_t kmax;                           /* |k| of any sample in the volume is below */
    uint8_t kind[3];                        /* per axis: 0 qk = 0, 1 linear, 2 divide per ray */
} dctvol__rview;

typedef struct dctvol_renderer {
    /* private: */
    uint32_t magic;
    uint32_t dims[3];
    unsigned type, bits, mode, path;
    int32_t vmin, vmax;                     /* value range of the type and bits */
    uint32_t mb_count[3], mb_total;
    dctvol_render_opts opts;                /* defaults filled in */
    dctvol_render_stats stats;
    uint32_t width, height;
    int order_sign[3], order_axes[3];
    dctvol__rview v;
    uint32_t term16;                        /* stored alpha >= term16: ray has terminated */
    uint32_t term24;                        /* fixed path: Acc (Q24) >= term24 stops the ray */
    unsigned jitter;                        /* 1: ray starts jittered (DCTVOL_JITTER_ON) */
#if !DCTVOL_NO_FLOAT
    float term;                             /* float path */
#endif
    /* classification */
    unsigned gw, shade, nlights, two_sided;
    dctvol__map map;
    uint16_t nzero;                         /* integer intervals of values where g_map = 0 */
    int32_t zlo[DCTVOL__MAPSEG + 1], zhi[DCTVOL__MAPSEG + 1];
#if !DCTVOL_NO_FLOAT
    float f_ex, f_gfull_inv, f_amb, f_kd, f_ks, f_shin;
    float f_grad[3];                        /* 1 / spacing */
    float f_light[DCTVOL_MAX_LIGHTS][3], f_half[DCTVOL_MAX_LIGHTS][3];
#endif
    int32_t i_ex16;                         /* step, Q16 (alpha correction exponent) */
    int32_t i_shin16;                       /* shininess, Q16 */
    int spec_lut;                           /* 1: x^shininess from spec (shininess <= 32) */
    union {
#if !DCTVOL_NO_FLOAT
        float f[DCTVOL__SPEC_N + 2];        /* (i / N)^shininess; entry N + 1 repeats N */
#endif
        uint32_t i[DCTVOL__SPEC_N + 2];     /* the same in Q16 */
    } spec;
    int32_t i_amb, i_kd, i_ks;              /* Q16 */
    int32_t i_grad[3];                      /* round(2^14 s_min / s), the central-difference weight */
    uint64_t i_efull;                       /* 2^15 s_min G: |e| of full weight */
    uint64_t i_wrecip;                      /* 2^48 / i_efull */
    int32_t i_light[DCTVOL_MAX_LIGHTS][3], i_half[DCTVOL_MAX_LIGHTS][3]; /* Q16 */
    uint32_t log2t[257], exp2t[257];        /* log2(1 + i/256) Q24, 2^(i/256) Q30 */
#if !DCTVOL_NO_FLOAT
    float mip_w0, mip_scale;                /* MIP: (value - w0) * scale in 0..1 */
#endif
    int64_t mip_i0, mip_d1;                 /* fixed MIP: w0 - vmin and w1 - w0, Q16 */
    int64_t mip_iscale;                     /* 65535 / ((w1 - w0) 2^16), Q40 */
    uint32_t rsq[48];                       /* 1 / sqrt((i + 16.5) / 64), Q30 */
    uint32_t dc_sd_q8;                      /* DC approximation: sd bound in 1/256 */
    unsigned lod;                           /* the frame's level (the step follows it) */
    int32_t lod_q16;                        /* log2(voxels per pixel), Q16 (dctvol__view_init) */
    int32_t i_grad_l[DCTVOL_LOD_LEVELS][3]; /* i_grad of each level (neighbours 2^l voxels apart) */
#if !DCTVOL_NO_FLOAT
    float f_grad_l[DCTVOL_LOD_LEVELS][3];
#endif
    /* one macro-block */
    dctvol_mb_info mb;
    uint32_t mb_no;
    unsigned lvl;                           /* its level: the voxel arrays hold its cells */
    int64_t lv_org[3];                      /* level > 0: position of array index 0, Q32 voxels */
    int32_t lv_g0[3], lv_n[3];              /* level > 0: first cell of the arrays (-1: a copy of
                                             * cell 0), cells per axis */
    int32_t c0[3], c1[3];                   /* owned cells, local */
    int32_t v0[3], v1[3];                   /* voxels those cells use, local */
    int64_t lo_q[3], hi_q[3];               /* sample region, global Q32, inclusive */
    int32_t corner[3];                      /* index step to the cell's far corner (0 if L = 1) */
    int16_t gm[3][DCTVOL_MB], gp[3][DCTVOL_MB]; /* index steps to the gradient neighbours */
    uint16_t rowmask[DCTVOL_MB];            /* 0xffff for x in v0[0]..v1[0], else 0 */
    uint8_t gd[3][DCTVOL_MB];               /* i+ - i-: 2 central, 1 one-sided, 0 if L = 1 */
    dctvol_block_stats bstats[DCTVOL_MB_BLOCKS];
    uint8_t bact[DCTVOL_MB_BLOCKS];         /* decision per block */
    int two_pass, mb_exact;
    uint32_t mask[DCTVOL_MB * DCTVOL_MB];   /* per (z, y): bit x = cell (x, y, z) not transparent */
    uint8_t brick[64];                      /* per (z/4, y/4): bit x/4 = a 4^3 brick not transparent */
    uint16_t bmax[512];                     /* MIP: largest voxel a 4^3 brick of cells uses */
    /* Voxel storage. The classified arrays overlap the upper part of vox;
     * classification goes up in z and writes slice z only below slice z - 1
     * of vox (lib/render_internal.h). */
    union {
        struct {
            uint16_t alpha[DCTVOL_MB_VOXELS];     /* corrected opacity, 65535 = 1 */
            uint8_t rgb[DCTVOL_MB_VOXELS][3];     /* shaded colour, not premultiplied */
        } c;
        struct {
            uint8_t pad[102400];
            uint16_t vox[DCTVOL_MB_VOXELS];       /* value - vmin */
        } v;
        uint64_t align;
    } w;
} dctvol_renderer;

/*
 * Check and precompute a frame: info from dctvol_decoder_info (or
 * dctvol_raw_info), camera, transfer function, options (NULL = defaults).
 * Resets the counters. Errors: DCTVOL_E_ARG for a bad camera (zero or too
 * large size, NaN or infinity, negative zoom or step, non-orthonormal
 * matrix, a view too extreme for the fixed-point sample grid), bad info or
 * options (and DCTVOL_PATH_FLOAT when built with DCTVOL_NO_FLOAT);
 * DCTVOL_E_TF for a transfer function with unsorted, non-finite or
 * out-of-range points or parameters (docs/RENDER.md lists every rule);
 * DCTVOL_E_VERSION for a format 2 file (no overlap between macro-blocks:
 * a macro-block alone lacks its neighbours' layers); render one as the raw
 * volume of a dctvol_decoded source (dctvol.h), as dctvol-render does.
 * After an error r is unusable until the next successful init.
 */
DCTVOL_API int dctvol_render_init(dctvol_renderer *r, const dctvol_info *info, const dctvol_camera *cam,
                                  const dctvol_transfer *tf, const dctvol_render_opts *opts);

/* The k-th macro-block (file number) in front-to-back order for the view,
 * k < mb_total (UINT32_MAX otherwise); independent of the data (Section V):
 * each axis of the macro-block grid in the direction of the view's
 * component along it, so that every ray meets macro-blocks in increasing k.
 * O(1), no table. */
DCTVOL_API uint32_t dctvol_render_order_at(const dctvol_renderer *r, uint32_t k);

/* Set a tile's accumulation buffer to transparent black (DCTVOL_E_ARG for
 * an empty tile, a NULL buffer or a stride below the width). */
DCTVOL_API int dctvol_tile_clear(dctvol_tile *t);

/* Render one macro-block of dec into the tile. Call in the order of
 * dctvol_render_order_at (each at most once a frame). dec must hold the file
 * r was set up for (DCTVOL_E_ARG otherwise); decoder errors are returned as
 * they are (dctvol_decoder_error_mb tells the macro-block). */
DCTVOL_API int dctvol_render_mb(dctvol_renderer *r, dctvol_decoder *dec, uint32_t mb, dctvol_tile *tile);

/* The same at a level of the caller's choice (0..3; regions of interest):
 * the macro-block's cells at that level, sampled at the frame's step (which
 * follows opts.lod: a level finer than the frame's is undersampled along
 * the ray, a coarser one oversampled). DCTVOL_E_ARG for a level above 3. */
/* The frame's level of detail (opts.lod, or what DCTVOL_LOD_AUTO chose);
 * 0 before a successful init. */
DCTVOL_API unsigned dctvol_render_lod(const dctvol_renderer *r);

DCTVOL_API int dctvol_render_mb_level(dctvol_renderer *r, dctvol_decoder *dec, uint32_t mb, unsigned level,
                                      dctvol_tile *tile);

/* All macro-blocks in order; stops at the first error. */
DCTVOL_API int dctvol_render(dctvol_renderer *r, dctvol_decoder *dec, dctvol_tile *tile);

/* An uncompressed volume: dims x voxels of type, little-endian, x fastest,
 * at offset in src ("original" rendering). */
typedef struct dctvol_raw_volume {
    dctvol_source src;
    uint64_t offset;
    uint32_t dims[3];
    unsigned type, bits;
    float spacing[3];
} dctvol_raw_volume;

/* A dctvol_info describing a raw volume (dims, type, bits (0 = the whole
 * type), spacing (0 = 1), value range and level shift of the type and bits,
 * macro-block grid; the file-format fields 0), for dctvol_render_init.
 * DCTVOL_E_ARG or DCTVOL_E_DIMS for a bad description. */
DCTVOL_API int dctvol_raw_info(const dctvol_raw_volume *v, dctvol_info *info);

/*
 * Format 2 files (every voxel coded once, which dctvol_render does not
 * take): the decoded volume of a dctvol_decoded source (dctvol.h) as a raw
 * volume. dctvol_decoded_raw describes it (its bytes, the file's
 * dimensions, type, bits and spacing); set the renderer up with
 * dctvol_raw_info of that. dctvol_render_decoded renders it as
 * dctvol_render_raw would, the same picture, and skips the macro-blocks
 * (the renderer's, format 1's partition of the dimensions) that
 * dctvol_render would skip on their range, the union of the file's index
 * ranges they meet (dctvol_decoded_range), when d decodes the lossy layer
 * with the accurate IDCT: the ranges bound those voxels exactly. No
 * levels, no block skipping. Since 2.3.0.
 */
DCTVOL_API int dctvol_decoded_raw(const dctvol_decoded *d, dctvol_raw_volume *out);
DCTVOL_API int dctvol_render_mb_decoded(dctvol_renderer *r, dctvol_decoded *d, uint32_t mb, dctvol_tile *tile);
DCTVOL_API int dctvol_render_decoded(dctvol_renderer *r, dctvol_decoded *d, dctvol_tile *tile);

/* Render one macro-block / all of a raw volume, with the same code: the
 * macro-block's voxels are read one row at a time through src.read (values
 * beyond the declared bits are clamped), edge voxels repeated past the
 * volume as the codec does. No skipping (there is no index). */
DCTVOL_API int dctvol_render_mb_raw(dctvol_renderer *r, const dctvol_raw_volume *v, uint32_t mb, dctvol_tile *tile);
DCTVOL_API int dctvol_render_raw(dctvol_renderer *r, const dctvol_raw_volume *v, dctvol_tile *tile);

/* The tile as 8-bit RGBA, rows of stride bytes: the image composited over
 * black (colour premultiplied) and its coverage as alpha. MIP tiles give
 * grey levels with alpha 255 where a ray met the volume. docs/RENDER.md
 * fixes every rule of the rendering. */
DCTVOL_API int dctvol_render_finish(const dctvol_renderer *r, const dctvol_tile *tile, uint8_t *rgba8, size_t stride);

/* Counters of the frame so far. */
DCTVOL_API int dctvol_render_get_stats(const dctvol_renderer *r, dctvol_render_stats *out);

/* ---- frame reuse: a cache of decoded macro-blocks (lib/cache.c) ------------------- */

/*
 * A cache of decoded macro-blocks in memory the caller gives, so that later
 * frames of the same file (another camera, another transfer function) skip
 * the entropy decoding and the inverse transforms of the macro-blocks it
 * holds. It keeps, per macro-block, its index entry, the transform-domain
 * statistics of its blocks and the voxels (value - vmin, 16 bits) of every
 * block that was inverse transformed; blocks that a frame filled with their
 * mean (provably transparent, or the DC approximation) are marked, so that
 * a later frame that needs their voxels decodes the macro-block again. A
 * rendering from the cache is the same picture, bit for bit, as without
 * it; only the counters of work (mb_cached, blocks_*, bytes_read) differ.
 *
 * Memory: the caller's `bytes` hold everything (about 1,060 bytes per 8^3
 * block of a macro-block, plus a small table per entry); nothing is
 * allocated and nothing points outside it. dctvol_cache_bytes() says how
 * much holds a whole file. When it is full, the least recently used entry
 * that the current frame has not used is replaced; entries the current
 * frame used are kept, so a turntable larger than the budget keeps a
 * stable part of it instead of replacing everything every frame. Call
 * dctvol_cache_frame() at the start of each frame.
 *
 * A cache serves one file at a time: the first render with it binds it to
 * the decoder's file (dimensions, type, bits, size, index offset, IDCT);
 * a render with another file empties it first. It is used by one thread
 * at a time, unless lock callbacks are set (dctvol_cache_set_lock; the
 * parallel module does this for its workers).
 */
typedef struct dctvol_cache_stats {
    uint64_t hits, misses;    /* look-ups that found / did not find a usable entry */
    uint64_t inserts, evictions;
    uint64_t bytes_total;     /* the caller's buffer, as given */
    uint64_t bytes_used;      /* of the block storage, in use now */
    uint32_t entries;         /* macro-blocks held */
    uint32_t capacity_blocks; /* 8^3 blocks it can hold */
} dctvol_cache_stats;

typedef struct dctvol_mb_cache {
    /* private: */
    uint32_t magic;
    uint32_t nchunks, nentries, hash_mask;
    uint8_t *chunks;          /* nchunks x DCTVOL__CACHE_CHUNK bytes */
    uint32_t *chunk_next;
    uint32_t *hash;           /* entry + 1 or 0, open addressing */
    void *entries;
    uint32_t free_chunk, nfree, free_entry;
    uint32_t lru_head, lru_tail;
    uint32_t epoch;
    int bound;
    uint32_t id_dims[3];
    uint32_t id_type, id_bits, id_idct, id_mbs;
    uint64_t id_size, id_index;
    dctvol_cache_stats st;
    void (*lock)(void *ctx);
    void (*unlock)(void *ctx);
    void *lock_ctx;
} dctvol_mb_cache;

/* Bytes of cache memory that hold every macro-block of the file described
 * by info (0 if info is not valid); a budget above it is not used. */
DCTVOL_API uint64_t dctvol_cache_bytes(const dctvol_info *info);

/* Lay the cache out in mem[0..bytes) (any alignment; at least one macro-
 * block's worth is useful, less is accepted and caches nothing). The
 * memory must outlive the cache; it is not freed. DCTVOL_E_ARG for NULL
 * c, or NULL mem with bytes > 0. */
DCTVOL_API int dctvol_cache_init(dctvol_mb_cache *c, void *mem, size_t bytes);

/* Start a frame: the entries it uses are kept when the cache is full. */
DCTVOL_API int dctvol_cache_frame(dctvol_mb_cache *c);

/* Drop every entry (the memory stays the cache's). */
DCTVOL_API int dctvol_cache_clear(dctvol_mb_cache *c);

DCTVOL_API int dctvol_cache_get_stats(const dctvol_mb_cache *c, dctvol_cache_stats *out);

/* Lock callbacks around every change of the cache's tables, for a cache
 * shared by threads (lock NULL: none, one thread at a time). Copies into
 * and out of an entry happen outside the lock; the entry is pinned. */
DCTVOL_API int dctvol_cache_set_lock(dctvol_mb_cache *c, void (*lock)(void *ctx), void (*unlock)(void *ctx),
                                     void *ctx);

/* dctvol_render_mb / dctvol_render through a cache (c may be NULL: the
 * same as without). */
DCTVOL_API int dctvol_render_mb_cached(dctvol_renderer *r, dctvol_decoder *dec, dctvol_mb_cache *c, uint32_t mb,
                                       dctvol_tile *tile);
DCTVOL_API int dctvol_render_cached(dctvol_renderer *r, dctvol_decoder *dec, dctvol_mb_cache *c, dctvol_tile *tile);

#ifdef __cplusplus
}
#endif

#endif /* DCTVOL_RENDER_H */
