/*
 * dctvol-render - volume rendering of a .dcv file straight from the
 * compressed data, one 32^3 macro-block at a time (dctvol_render.h), or of
 * the uncompressed original (a raw or NRRD volume) with the same ray
 * caster, to an 8-bit PNG.
 *
 * The image is rendered tile by tile when --tile asks: for each tile the
 * accumulation buffer (4 x uint16 per pixel, of the tile's size only) is
 * cleared, every macro-block is rendered into it front to back, and it is
 * finished into 8-bit rows of the picture, which go to the PNG writer row
 * by row. With one tile across, the rows are finished from the tile when
 * the writer asks for them; with several, a band of tiles must be complete
 * before its first row can go, so the band's 8-bit rows are either kept in
 * memory (W x tile_h x 4 bytes) or, when that is over BAND_MEMORY_MAX or
 * --spill asks, written to an anonymous temporary file and read back a row
 * at a time. The memory the renderer itself needs is the renderer and
 * decoder states plus the tile buffer; --stats prints it.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "dctvol_render.h"
#include "dctvol_thread.h"
#include "tool.h"
#include "tool_http.h"

#define TF_FILE_MAX (1u << 20)  /* largest --tf file */
#define BAND_MEMORY_MAX (1u << 20) /* larger bands of tiles go to a temporary file */
#define DEFAULT_SIZE 512
/* Default --cache with several frames: the whole file's decoded size, up to
 * this (512 MiB); one frame gets none (it could not reuse anything). */
#define DEFAULT_CACHE_MAX ((uint64_t)512 << 20)
#define MAX_FRAMES 100000

static const unsigned char dcv_magic[8] = {0x89, 'D', 'C', 'V', '\r', '\n', 0x1a, '\n'};

static void usage(void)
{
    const char *name, *desc;
    unsigned k;

    printf(
        "usage: dctvol-render IN OUT.png [options]\n"
        "\n"
        "Renders IN, a .dcv file (straight from the compressed data, one macro-block at\n"
        "a time) or an uncompressed volume, the \"original\": headerless little-endian\n"
        "raw data with --dims and --type, or a NRRD, NIfTI or MetaImage file (the\n"
        "readers of dctvol-compress: a data file a header names only inside the\n"
        "header's folder and only a regular file).\n"
        "Parallel projection; writes an 8-bit RGB PNG (the picture over --background).\n"
        "A .dcv may also be an http:// or https:// URL (docs/REMOTE.md); --stats then adds\n"
        "http_requests, http_bytes (fetched) and the other http_* counters.\n"
        "\n"
        "Input (raw volumes only, except --spacing):\n"
        "  --dims XxYxZ --type u8|u16|i16   size and voxel type of a raw volume\n"
        "  --bits N            bits used, 1..8 or 1..16 (default: the type; 12 for CT\n"
        "                      in u16)\n"
        "  --spacing x,y,z     voxel spacing (default: the file's, else 1,1,1)\n"
        "  --any-data-file     let a header name a data file anywhere (a regular file)\n"
        "View:\n"
        "  --view az,el[,roll] degrees (default 0,0,0: looking along +y, image up = +z;\n"
        "                      azimuth turns about z, elevation tilts towards +z, roll\n"
        "                      turns the image); with a patient space in the file\n"
        "                      (LPS or RAS) about the patient's axes: 0,0 faces the\n"
        "                      patient, superior up, the patient's left on the right\n"
        "  --view anterior|posterior|left|right|superior|inferior\n"
        "                      named views in patient space (docs/GEOMETRY.md)\n"
        "  --size WxH          image size, 1..%d each (default %dx%d)\n"
        "  --zoom z            magnification, 0.001..1000, of what --fit frames (with\n"
        "                      --fit volume, 1: the volume's bounding sphere spans the\n"
        "                      smaller image side)\n"
        "  --pan x,y           shift in pixels (x right, y down) of what --fit frames\n"
        "  --fit content|volume  frame the macro-blocks the transfer function does not\n"
        "                      leave out (default; .dcv only: their index ranges; a raw\n"
        "                      input is framed by the volume), or the whole volume;\n"
        "                      --zoom and --pan apply on top\n"
        "  --step s            sample spacing along rays, in units of the smallest voxel\n"
        "                      spacing, 0.01..100 (default 0.5)\n"
        "Classification:\n"
        "  --preset NAME       built-in transfer function (default mip), see below\n"
        "  --tf FILE           transfer function file, format below\n"
        "  --print-preset NAME print the preset as a --tf file and exit\n",
        DCTVOL_MAX_IMAGE, DEFAULT_SIZE, DEFAULT_SIZE);
    printf(
        "Renderer:\n"
        "  --float | --fixed   floating-point (default) or integer-only ray segments\n"
        "  --termination a     early ray termination opacity, 0 < a <= 1 (default\n"
        "                      0.98; 1 = never)\n"
        "  --dc-approx n,sd    fill 8^3 blocks whose last non-zero zigzag index is <= n\n"
        "                      (0..511) and standard deviation <= sd (0..1e30, voxel\n"
        "                      units; from 2^24 on every block qualifies) with their\n"
        "                      mean (paper, Section VIII.C; not exact)\n"
        "  --no-skip           no exact skipping of transparent macro-blocks and blocks\n"
        "  --lod auto|0|1|2|3  level of detail: decode every macro-block at 1/2^level of\n"
        "                      the resolution from the DCT's low frequencies, samples\n"
        "                      2^level times as far apart (default 0: full resolution;\n"
        "                      auto: from the voxels per pixel, docs/RENDER.md section 8)\n"
        "  --lod-bias b        with --lod auto, -8..8 added to log2(voxels per pixel):\n"
        "                      below 0 sharper, above 0 coarser (default 0)\n"
        "  --jitter on|off|auto  ray starts jittered by a hash of the pixel (moire of\n"
        "                      coarse steps becomes fine noise) or all at t = 0;\n"
        "                      default auto: on for --step >= 0.75\n"
        "  --tile WxH          render tile by tile with an accumulation buffer of WxH\n"
        "                      pixels only (the picture is the same)\n"
        "  --spill, --no-spill with several tiles across, keep each finished band of\n"
        "                      tiles in a temporary file (--spill) or in memory\n"
        "                      (--no-spill); default: a file if the band is over 1 MiB\n"
        "  --max-voxels N      refuse a volume of more voxels (default 2^36)\n"
        "  --threads N         workers, 1..256 (default: the online processors); the\n"
        "                      picture is the same for every N\n"
        "Frames:\n"
        "  --frames N          a turntable of N frames (1..%d), written to OUT with\n"
        "                      a 4-digit frame number before the extension:\n"
        "                      out.png -> out-0000.png, out-0001.png, ...\n"
        "  --orbit DEG         azimuth step between frames (default 360 / N)\n"
        "  --cache BYTES       memory for decoded macro-blocks that later frames reuse\n"
        "                      (K, M, G suffixes; 0 = none); default with --frames:\n"
        "                      what the whole file needs, at most 512M; one frame: 0\n"
        "Output:\n"
        "  --background R,G,B  0..255 each (default 0,0,0)\n"
        "  --alpha             write RGBA (coverage as alpha, colour not premultiplied)\n"
        "                      instead of RGB over the background\n"
        "  --stats             print \"key: value\" lines: zoom and pan (after --fit),\n"
        "                      time_ms, mb_total, mb_read,\n"
        "                      mb_rendered, mb_cached (of them, from the cache),\n"
        "                      lod (the level), mb_lod (macro-blocks at a level > 0),\n"
        "                      mb_skipped, mb_culled (macro-block counts add up over\n"
        "                      the tiles and workers), blocks_idct, blocks_dc,\n"
        "                      blocks_skipped, samples, bytes_read, threads,\n"
        "                      renderer_bytes, decoder_bytes (per worker),\n"
        "                      tile_bytes, cache_bytes and memory_bytes (the sum),\n"
        "                      band (none, memory or file), band_bytes (8-bit rows\n"
        "                      in memory) and spill_bytes (written to the file); with\n"
        "                      --frames a block per frame, starting \"frame: K\"\n"
        "\n",
        MAX_FRAMES);
    printf(
        "Transfer function files: one \"keyword arguments\" a line, # starts a comment:\n"
        "  mode composite|mip         compositing (default) or maximum intensity\n"
        "  units value|fraction|HU|physical\n"
        "                             positions below are voxel values (default),\n"
        "                             fractions of the type's value range [vmin, vmax],\n"
        "                             or the volume's physical values (its rescale; HU:\n"
        "                             its unit must be HU); before the first position\n"
        "  alpha VALUE A              opacity point, A in 0..1 per unit path length\n"
        "  color VALUE R G B          colour point, each 0..1 (default: white)\n"
        "  gradient on [FULL] | off   opacity times min(1, |grad| / FULL) (FULL per world\n"
        "                             unit; omitted or 0: (vmax - vmin) / 8); default off\n"
        "  shading on|off             Blinn-Phong shading (default on)\n"
        "  two-sided on|off           light both sides of surfaces: |n.l|, |n.h| (default\n"
        "                             off: only the side the normal faces)\n"
        "  ambient X | diffuse X | specular X    0..16 (defaults 0.3, 0.7, 0.2)\n"
        "  shininess X                0..1000 (default 16)\n"
        "  light X Y Z                direction towards a light in view space (x right,\n"
        "                             y up, z to the viewer), up to %d (default 0 0 1)\n"
        "  mip-window LO HI           values shown black..white (default: automatic on a\n"
        "                             .dcv, see the mip preset; raw input: value range)\n"
        "Points are linear in between and constant beyond; values must increase, at\n"
        "most %d alpha and %d color points; composite mode needs an alpha point.\n"
        "\n"
        "Presets. Their positions are fractions of the value range [vmin, vmax] of the\n"
        "type and bit depth (0..4095 for 12-bit data, 0..255 for 8-bit, -2048..2047 for\n"
        "12-bit i16), so they scale with the bit depth. The CT presets assume CT numbers\n"
        "with air at the bottom; they were set on the 12-bit pelvis (Hounsfield-like,\n"
        "water near 1000 = 0.244, bone 0.3..0.62) and the 8-bit CT head (soft tissue\n"
        "0.31..0.34, bone 0.6..1) of ../shared/data: skin between air and fat\n"
        "(0.08..0.2), bone from 0.33 (1351 at 12 bits, 84 at 8 bits). On a volume\n"
        "whose values are declared HU (a geometry block with unit HU: dctvol-compress\n"
        "--rescale m,b --unit HU) ct-bone, ct-skin and ct-bone-skin are the -hu\n"
        "presets, in Hounsfield units (skin -700..-350 HU, bone from 300 HU), whatever\n"
        "the storage. MRI presets: on a .dcv, mri-brain and mri-head are placed by the\n"
        "histogram of the 8^3 blocks' means (the DC section): b its 0.5th percentile,\n"
        "t Otsu's threshold, r the 95th percentile above t (docs/GEOMETRY.md section\n"
        "4); the fractions below are what that gives on 8-bit Colin 27 (b, t, r = 0,\n"
        "44, 114), and what raw inputs get. --print-preset shows each as a --tf file:\n",
        DCTVOL_MAX_LIGHTS, DCTVOL_TF_MAX, DCTVOL_TF_MAX);
    for (k = 0; tool_tf_preset_at(k, &name, &desc, NULL) == 0; k++)
        printf("  %-15s %s\n", name, desc);
}

typedef struct options {
    const char *in_path, *out_path;
    const char *view_name;  /* --view anterior etc., or NULL */
    int fit_content;        /* --fit content: zoom and pan to what the transfer function shows */
    unsigned in_flags;      /* tool_input_probe: --any-data-file */
    uint32_t dims[3];
    unsigned type;
    long bits;
    float spacing[3];
    dctvol_camera cam;
    const char *preset, *tf_path;
    dctvol_render_opts ro;
    uint32_t tile_w, tile_h;
    int stats, alpha_out;
    int spill;            /* -1 never, 0 auto, 1 always */
    unsigned bg[3];
    unsigned threads;     /* 0: not given */
    long frames;
    double orbit;
    int orbit_set;
    int64_t cache;        /* bytes, -1: default */
} options;

/* ---- option values ------------------------------------------------------------------- */

/* "a,b[,c...]": between nmin and nmax finite numbers in [lo, hi]. */
/* "WxH", each 1..max. */
static int parse_wh(const char *s, long max, uint32_t *w, uint32_t *h)
{
    char buf[32];
    const char *x = strpbrk(s, "xX");
    size_t len;
    long a, b;

    if (x == NULL || (len = (size_t)(x - s)) == 0 || len >= sizeof buf)
        return -1;
    memcpy(buf, s, len);
    buf[len] = '\0';
    if (buf[0] == '-' || x[1] == '-' || tool_parse_long(buf, 1, max, &a) != 0 ||
        tool_parse_long(x + 1, 1, max, &b) != 0)
        return -1;
    *w = (uint32_t)a;
    *h = (uint32_t)b;
    return 0;
}

static void parse_options(int argc, char **argv, options *o)
{
    const char *v;
    double d[4];
    unsigned n, k;
    int i, have_path = 0;

    o->in_path = argv[1];
    o->out_path = argv[2];
    o->cam.width = o->cam.height = DEFAULT_SIZE;
    o->cam.zoom = 1;
    o->fit_content = 1;
    o->frames = 1;
    o->cache = -1;
    for (i = 3; i < argc; i++) {
        uint64_t bytes;
        if (tool_threads_opt(argc, argv, &i, &o->threads) || tool_limits_opt(argc, argv, &i)) {
            continue;
        } else if (tool_opt(argc, argv, &i, "--frames", &v)) {
            if (tool_parse_long(v, 1, MAX_FRAMES, &o->frames) != 0)
                tool_usage_error("--frames", "expected 1..%d, not \"%s\"", MAX_FRAMES, v);
        } else if (tool_opt(argc, argv, &i, "--orbit", &v)) {
            if (tool_parse_double(v, -360, 360, &o->orbit) != 0)
                tool_usage_error("--orbit", "expected degrees in -360..360, not \"%s\"", v);
            o->orbit_set = 1;
        } else if (tool_opt(argc, argv, &i, "--cache", &v)) {
            if (tool_parse_bytes(v, &bytes) != 0 || bytes > SIZE_MAX / 2)
                tool_usage_error("--cache", "expected a byte count (K, M, G suffixes), not \"%s\"", v);
            o->cache = (int64_t)bytes;
        } else if (tool_opt(argc, argv, &i, "--dims", &v)) {
            if (tool_parse_dims(v, o->dims) != 0)
                tool_usage_error("--dims", "expected XxYxZ, each 1..%lu, not \"%s\"",
                                 (unsigned long)DCTVOL_MAX_DIM, v);
        } else if (tool_opt(argc, argv, &i, "--type", &v)) {
            if (tool_parse_type(v, &o->type) != 0)
                tool_usage_error("--type", "expected u8, u16 or i16, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--bits", &v)) {
            if (tool_parse_long(v, 1, 16, &o->bits) != 0)
                tool_usage_error("--bits", "expected 1..16, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--spacing", &v)) {
            if (tool_parse_spacing(v, o->spacing) != 0)
                tool_usage_error("--spacing", "expected three numbers x,y,z within 1e-12..1e12 and 1e4 of each other, not \"%s\"",
                                 v);
        } else if (tool_opt(argc, argv, &i, "--view", &v)) {
            /* patient views as azimuth and elevation from the anterior view (docs/GEOMETRY.md) */
            static const struct {
                const char *name;
                float az, el;
            } named[] = {{"anterior", 0, 0},  {"posterior", 180, 0},  {"left", 90, 0},
                         {"right", -90, 0},   {"superior", 180, -90}, {"inferior", 0, 90}};
            size_t kv;
            o->view_name = NULL;
            for (kv = 0; kv < sizeof named / sizeof named[0]; kv++)
                if (strcmp(v, named[kv].name) == 0) {
                    o->view_name = named[kv].name;
                    o->cam.azimuth = named[kv].az;
                    o->cam.elevation = named[kv].el;
                    o->cam.roll = 0;
                }
            if (o->view_name == NULL) {
                if (tool_parse_list(v, 2, 3, -1e6, 1e6, d, &n) != 0)
                    tool_usage_error("--view", "expected az,el or az,el,roll in degrees, or anterior, posterior, "
                                               "left, right, superior, inferior, not \"%s\"",
                                     v);
                o->cam.azimuth = (float)d[0];
                o->cam.elevation = (float)d[1];
                o->cam.roll = n == 3 ? (float)d[2] : 0.0f;
            }
        } else if (tool_opt(argc, argv, &i, "--size", &v)) {
            if (parse_wh(v, DCTVOL_MAX_IMAGE, &o->cam.width, &o->cam.height) != 0)
                tool_usage_error("--size", "expected WxH, each 1..%d, not \"%s\"",
                                 DCTVOL_MAX_IMAGE, v);
        } else if (tool_opt(argc, argv, &i, "--zoom", &v)) {
            if (tool_parse_double(v, 0.001, 1000, &d[0]) != 0)
                tool_usage_error("--zoom", "expected a number in 0.001..1000, not \"%s\"", v);
            o->cam.zoom = (float)d[0];
        } else if (tool_opt(argc, argv, &i, "--fit", &v)) {
            if (strcmp(v, "content") == 0)
                o->fit_content = 1;
            else if (strcmp(v, "volume") == 0)
                o->fit_content = 0;
            else
                tool_usage_error("--fit", "expected volume or content, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--pan", &v)) {
            if (tool_parse_list(v, 2, 2, -1e6, 1e6, d, &n) != 0)
                tool_usage_error("--pan", "expected x,y in pixels, not \"%s\"", v);
            o->cam.pan[0] = (float)d[0];
            o->cam.pan[1] = (float)d[1];
        } else if (tool_opt(argc, argv, &i, "--step", &v)) {
            if (tool_parse_double(v, 0.01, 100, &d[0]) != 0)
                tool_usage_error("--step", "expected a number in 0.01..100, not \"%s\"", v);
            o->cam.step = (float)d[0];
        } else if (tool_opt(argc, argv, &i, "--preset", &v)) {
            if (tool_tf_preset(v) == NULL)
                tool_usage_error("--preset", "no preset \"%s\"", v);
            o->preset = v;
        } else if (tool_opt(argc, argv, &i, "--tf", &v)) {
            o->tf_path = v;
        } else if (tool_opt(argc, argv, &i, "--dc-approx", &v)) {
            if (tool_parse_list(v, 2, 2, 0, 1e30, d, &n) != 0 || d[0] > 511 || d[0] != floor(d[0]))
                tool_usage_error("--dc-approx", "expected n,sd with n in 0..511 and 0 <= sd <= 1e30, "
                                                "not \"%s\"",
                                 v);
            o->ro.dc_approx = 1;
            o->ro.dc_n = (unsigned)d[0];
            o->ro.dc_sd = (float)d[1];
        } else if (tool_opt(argc, argv, &i, "--termination", &v)) {
            if (tool_parse_double(v, 0, 1, &d[0]) != 0 || !(d[0] > 0))
                tool_usage_error("--termination", "expected an opacity 0 < a <= 1, not \"%s\"",
                                 v);
            o->ro.termination = (float)d[0];
        } else if (tool_opt(argc, argv, &i, "--lod", &v)) {
            if (strcmp(v, "auto") == 0)
                o->ro.lod = DCTVOL_LOD_AUTO;
            else if (strlen(v) == 1 && v[0] >= '0' && v[0] <= '3')
                o->ro.lod = (unsigned)(v[0] - '0');
            else
                tool_usage_error("--lod", "expected auto, 0, 1, 2 or 3, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--lod-bias", &v)) {
            if (tool_parse_double(v, -8, 8, &d[0]) != 0)
                tool_usage_error("--lod-bias", "expected -8..8, not \"%s\"", v);
            o->ro.lod_bias = (float)d[0];
        } else if (tool_opt(argc, argv, &i, "--jitter", &v)) {
            if (strcmp(v, "on") == 0)
                o->ro.jitter = DCTVOL_JITTER_ON;
            else if (strcmp(v, "off") == 0)
                o->ro.jitter = DCTVOL_JITTER_OFF;
            else if (strcmp(v, "auto") == 0)
                o->ro.jitter = DCTVOL_JITTER_DEFAULT;
            else
                tool_usage_error("--jitter", "expected on, off or auto, not \"%s\"", v);
        } else if (tool_opt(argc, argv, &i, "--tile", &v)) {
            if (parse_wh(v, DCTVOL_MAX_IMAGE, &o->tile_w, &o->tile_h) != 0)
                tool_usage_error("--tile", "expected WxH, each 1..%d, not \"%s\"",
                                 DCTVOL_MAX_IMAGE, v);
        } else if (tool_opt(argc, argv, &i, "--background", &v)) {
            if (tool_parse_list(v, 3, 3, 0, 255, d, &n) != 0)
                tool_usage_error("--background", "expected R,G,B, each 0..255, not \"%s\"", v);
            for (k = 0; k < 3; k++) {
                if (d[k] != floor(d[k]))
                    tool_usage_error("--background", "expected integers 0..255, not \"%s\"", v);
                o->bg[k] = (unsigned)d[k];
            }
        } else if (strcmp(argv[i], "--fixed") == 0 || strcmp(argv[i], "--float") == 0) {
            unsigned path = strcmp(argv[i], "--fixed") == 0 ? DCTVOL_PATH_FIXED : DCTVOL_PATH_FLOAT;
            if (have_path && path != o->ro.path)
                tool_usage_error(argv[i], "cannot be combined with --%s",
                                 path == DCTVOL_PATH_FIXED ? "float" : "fixed");
            o->ro.path = path;
            have_path = 1;
        } else if (strcmp(argv[i], "--no-skip") == 0) {
            o->ro.no_skip = 1;
        } else if (strcmp(argv[i], "--any-data-file") == 0) {
            o->in_flags |= TOOL_INPUT_ANY_DATA_FILE;
        } else if (strcmp(argv[i], "--alpha") == 0) {
            o->alpha_out = 1;
        } else if (strcmp(argv[i], "--spill") == 0 || strcmp(argv[i], "--no-spill") == 0) {
            o->spill = argv[i][2] == 's' ? 1 : -1;
        } else if (strcmp(argv[i], "--stats") == 0) {
            o->stats = 1;
        } else {
            tool_usage_error(argv[i], "unknown option");
        }
    }
    if (o->preset != NULL && o->tf_path != NULL)
        tool_usage_error("--tf", "cannot be combined with --preset");
    if (o->preset == NULL && o->tf_path == NULL)
        o->preset = "mip";
    if (o->orbit_set && o->frames == 1)
        tool_usage_error("--orbit", "needs --frames N with N > 1");
    if (!o->orbit_set)
        o->orbit = 360.0 / (double)o->frames;
}

/* ---- input -------------------------------------------------------------------------- */

typedef struct volume {
    int is_dcv;
    FILE *f;           /* the .dcv */
    int fd;            /* its descriptor, for positional reads (pread: thread-safe) */
    tool_dcv_input url; /* or the .dcv at an http(s):// URL */
    tool_locked locked; /* the URL's reads serialized, for several workers */
    tool_input in;     /* the raw or NRRD volume */
    int in_open;
    void *map;         /* the raw volume's file, mapped (or NULL: pread) */
    size_t map_len;
    dctvol_mem_reader map_reader;
    int raw_fd;
    dctvol_source src;
    dctvol_raw_volume raw;
    dctvol_info info;
    /* a format 2 .dcv (no overlap): rendered as the raw volume its decoded
     * bytes make (dctvol_decoded: macro-blocks decoded into slots) */
    int f2;
    dctvol_info rinfo;          /* what the renderer is told: the raw volume's */
    dctvol_decoded decoded;
    void *decoded_mem;
} volume;

static dctvol_decoder dec;
static dctvol_renderer rend;

static void close_volume(volume *vol)
{
    if (vol->map != NULL)
        munmap(vol->map, vol->map_len);
    vol->map = NULL;
    tool_locked_close(&vol->locked);
    free(vol->decoded_mem);
    vol->decoded_mem = NULL;
    if (vol->f != NULL)
        fclose(vol->f);
    vol->f = NULL;
    if (vol->in_open)
        tool_input_close(&vol->in);
    vol->in_open = 0;
    tool_dcv_close(&vol->url);
}

/* Slots for a format 2 file's decoded macro-blocks: dctvol_decoded_slots,
 * or --cache BYTES when given (1 .. DCTVOL_DECODED_SLOTS_MAX). */

/* A format 2 .dcv (every voxel coded once): the renderer reads a macro-block
 * with its neighbours' layers, which the file does not repeat, so it renders
 * the decoded volume (dctvol_render_decoded: the raw path, skipping on the
 * index's ranges; the lossy layer, as for format 1), its macro-blocks
 * decoded into slots of memory; several workers have their own (the pool).
 * Prints the error, -1. */
static int open_format2(const options *o, volume *vol)
{
    uint32_t slots = dctvol_decoded_slots(&vol->info);
    int err;
    if (o->cache > 0) {
        const uint64_t n = (uint64_t)o->cache / DCTVOL_DECODED_SLOT;
        slots = n < 1 ? 1u : n > DCTVOL_DECODED_SLOTS_MAX ? DCTVOL_DECODED_SLOTS_MAX : (uint32_t)n;
    }
    if (posix_memalign(&vol->decoded_mem, 64, (size_t)slots * DCTVOL_DECODED_SLOT) != 0) {
        vol->decoded_mem = NULL;
        tool_error(o->in_path, "out of memory for %u decoded macro-blocks", slots);
        return -1;
    }
    if ((err = dctvol_decoded_init(&vol->decoded, &dec, NULL, vol->decoded_mem,
                                   (size_t)slots * DCTVOL_DECODED_SLOT)) != 0) {
        tool_error_code(o->in_path, err);
        return -1;
    }
    if ((err = dctvol_decoded_raw(&vol->decoded, &vol->raw)) != 0 ||
        (err = dctvol_raw_info(&vol->raw, &vol->rinfo)) != 0) {
        tool_error_code(o->in_path, err);
        return -1;
    }
    vol->f2 = 1;
    return 0;
}

/* The dctvol_info the renderer is set up with. */
static const dctvol_info *render_info(const volume *vol)
{
    return vol->f2 ? &vol->rinfo : &vol->info;
}

/* Open o->in_path as a .dcv (by its magic number) or as a raw/NRRD volume.
 * Prints the error and returns -1 on failure. */
static int open_volume(const options *o, volume *vol)
{
    const char *path = o->in_path;
    unsigned char magic[8];
    int err, k;

    if (tool_is_url(path)) {
        /* only .dcv files over HTTP (the decoder checks the magic number) */
        if (tool_dcv_open(&vol->url, path) != 0)
            return -1;
        vol->is_dcv = 1;
        vol->src = vol->url.src;
    } else {
        vol->f = fopen(path, "rb");
        if (vol->f == NULL) {
            tool_error(path, "cannot open: %s", strerror(errno));
            return -1;
        }
        vol->is_dcv = fread(magic, 1, 8, vol->f) == 8 && memcmp(magic, dcv_magic, 8) == 0;
        /* positional reads on the descriptor (pread): one call per segment,
         * and several workers may share it */
        vol->fd = fileno(vol->f);
        if (vol->is_dcv && (err = dctvol_source_fd(&vol->src, &vol->fd)) != 0) {
            tool_error_code(path, err);
            return -1;
        }
    }
    if (vol->is_dcv) {
        if (o->dims[0] || o->type || o->bits) {
            close_volume(vol);
            tool_usage_error(path, "is a .dcv file: --dims, --type and --bits are for raw input");
        }
        if ((err = dctvol_decoder_open(&dec, &vol->src, &tool_dcv_limits)) != 0 ||
            (err = dctvol_decoder_info(&dec, &vol->info)) != 0) {
            tool_error_code(path, err);
            return -1;
        }
        if (o->spacing[0] > 0)
            memcpy(vol->info.spacing, o->spacing, sizeof vol->info.spacing);
        if (dctvol_info_overlap(&vol->info) == 0 && open_format2(o, vol) != 0)
            return -1;
        return 0;
    }
    fclose(vol->f);
    vol->f = NULL;

    if (tool_input_probe(&vol->in, path, o->in_flags) != 0)
        return -1;
    vol->in_open = 1;
    if (vol->in.format != TOOL_FMT_RAW) {
        if ((o->dims[0] && memcmp(o->dims, vol->in.dims, sizeof o->dims) != 0) ||
            (o->type && o->type != vol->in.type)) {
            tool_error(path, "--dims/--type disagree with the file's header (%lux%lux%lu %s)",
                       (unsigned long)vol->in.dims[0], (unsigned long)vol->in.dims[1],
                       (unsigned long)vol->in.dims[2], tool_type_name(vol->in.type));
            return -1;
        }
        if (vol->in.gzip || (vol->in.big_endian && tool_type_bytes(vol->in.type) == 2)) {
            tool_error(path, "only raw little-endian data can be rendered in place (this "
                             "is %s); convert it or compress it with dctvol-compress",
                       vol->in.gzip ? "gzip-encoded" : "big-endian");
            return -1;
        }
    } else {
        if (o->dims[0] == 0 || o->type == 0) {
            close_volume(vol);
            tool_usage_error(path, "is not a .dcv file nor one of %s: a raw input needs --dims and --type", tool_input_formats);
        }
        memcpy(vol->in.dims, o->dims, sizeof o->dims);
        vol->in.type = o->type;
    }
    if ((unsigned long)o->bits > tool_type_bits(vol->in.type)) {
        close_volume(vol);
        tool_usage_error("--bits", "%ld is more than %s holds", o->bits,
                         tool_type_name(vol->in.type));
    }
    if (tool_input_start(&vol->in) != 0)
        return -1;
    /* The original is read where it lies: the file mapped, so that a
     * macro-block's rows are copies from the page cache, not a seek and a
     * read each (the honest baseline of the paper's Table VIII); pread on
     * the descriptor when it cannot be mapped. */
    {
        struct stat st;
        vol->raw_fd = fileno(vol->in.f);
        if (fstat(vol->raw_fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0 &&
            (uint64_t)st.st_size <= SIZE_MAX) {
            vol->map_len = (size_t)st.st_size;
            vol->map = mmap(NULL, vol->map_len, PROT_READ, MAP_PRIVATE, vol->raw_fd, 0);
            if (vol->map == MAP_FAILED)
                vol->map = NULL;
        }
        if (vol->map != NULL) {
            tool_out_guard_map(path);
            dctvol_source_memory(&vol->raw.src, &vol->map_reader, vol->map, vol->map_len);
        }
        else if ((err = dctvol_source_fd(&vol->raw.src, &vol->raw_fd)) != 0) {
            tool_error_code(path, err);
            return -1;
        }
    }
    vol->raw.offset = vol->in.data_offset;
    memcpy(vol->raw.dims, vol->in.dims, sizeof vol->raw.dims);
    vol->raw.type = vol->in.type;
    vol->raw.bits = o->bits ? (unsigned)o->bits : tool_type_bits(vol->in.type);
    for (k = 0; k < 3; k++) {
        float s = o->spacing[0] > 0 ? o->spacing[k] : vol->in.spacing[k];
        vol->raw.spacing[k] = s > 0 ? s : 1.0f;
    }
    if ((err = dctvol_raw_info(&vol->raw, &vol->info)) != 0) {
        tool_error_code(path, err);
        return -1;
    }
    return 0;
}

/* ---- transfer function -------------------------------------------------------------- */

/* The whole of a --tf file (at most TF_FILE_MAX bytes), malloc'd. */
static char *read_text(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    char *buf;
    size_t n;

    if (f == NULL) {
        tool_error(path, "cannot open: %s", strerror(errno));
        return NULL;
    }
    buf = (char *)malloc(TF_FILE_MAX + 1);
    if (buf == NULL) {
        tool_error(path, "out of memory");
        fclose(f);
        return NULL;
    }
    n = fread(buf, 1, TF_FILE_MAX + 1, f);
    if (ferror(f)) {
        tool_error(path, "read error");
        n = TF_FILE_MAX + 2;
    } else if (n > TF_FILE_MAX) {
        tool_error(path, "longer than %u bytes: not a transfer function file", TF_FILE_MAX);
    }
    fclose(f);
    if (n > TF_FILE_MAX) {
        free(buf);
        return NULL;
    }
    *len = n;
    return buf;
}

/*
 * A view in patient space (docs/GEOMETRY.md): azimuth, elevation and roll
 * as the library takes them, but about the patient's axes in LPS (+x left,
 * +y posterior, +z superior: at 0,0 the viewer faces the patient, superior
 * up, the patient's left on the image's right), turned into the storage
 * axes through the file's directions. 0, or -1 when the axes are not
 * orthogonal enough for a camera.
 */
/* Image right, image up and view direction of azimuth, elevation and roll,
 * as lib/render_view.c makes them (in double). */
static void view_rows(const dctvol_camera *cam, double rows[3][3])
{
    const double d2r = 3.14159265358979323846 / 180.0;
    const double az = cam->azimuth * d2r, el = cam->elevation * d2r, rl = cam->roll * d2r;
    const double sa = sin(az), ca = cos(az), se = sin(el), ce = cos(el), sr = sin(rl), cr = cos(rl);
    const double r0[3] = {ca, sa, 0}, u0[3] = {sa * se, -ca * se, ce};
    int c;
    rows[2][0] = -sa * ce;
    rows[2][1] = ca * ce;
    rows[2][2] = se;
    for (c = 0; c < 3; c++) {
        rows[0][c] = cr * r0[c] + sr * u0[c];
        rows[1][c] = cr * u0[c] - sr * r0[c];
    }
}

static int patient_camera(dctvol_camera *cam, const dctvol_geometry *g)
{
    double rows[3][3], w[3][3];
    int a, b;
    view_rows(cam, rows);
    for (a = 0; a < 3; a++) {
        double p[3];
        /* in the file's space: RAS negates LPS's x and y */
        p[0] = g->space == DCTVOL_SPACE_RAS ? -rows[a][0] : rows[a][0];
        p[1] = g->space == DCTVOL_SPACE_RAS ? -rows[a][1] : rows[a][1];
        p[2] = rows[a][2];
        for (b = 0; b < 3; b++) /* component along storage axis b */
            w[a][b] = g->direction[b][0] * p[0] + g->direction[b][1] * p[1] + g->direction[b][2] * p[2];
    }
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++) {
            const double dot = w[a][0] * w[b][0] + w[a][1] * w[b][1] + w[a][2] * w[b][2];
            if (fabs(dot - (a == b)) > 1e-4)
                return -1;
        }
    cam->use_matrix = 1;
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++)
            cam->matrix[3 * a + b] = (float)w[a][b];
    return 0;
}

/* 1 if the opacity map of tf is not 0 everywhere on [lo, hi] (composite;
 * MIP shows everything). */
static int tf_shows(const dctvol_transfer *tf, double lo, double hi)
{
    unsigned k;
    double a_lo = 0, a_hi = 0;
    if (tf->mode == DCTVOL_MODE_MIP || tf->nalpha == 0)
        return 1;
    for (k = 0; k < tf->nalpha; k++)
        if (tf->alpha[k].value > lo && tf->alpha[k].value < hi && tf->alpha[k].alpha > 0)
            return 1;
    /* the map at lo and hi: constant beyond the points, linear in between */
    for (k = 0; k < 2; k++) {
        const double x = k ? hi : lo;
        unsigned j;
        double a = x <= tf->alpha[0].value ? tf->alpha[0].alpha : tf->alpha[tf->nalpha - 1].alpha;
        for (j = 0; j + 1 < tf->nalpha; j++)
            if (x >= tf->alpha[j].value && x <= tf->alpha[j + 1].value) {
                const double w = tf->alpha[j + 1].value - tf->alpha[j].value;
                a = w > 0 ? tf->alpha[j].alpha + (x - tf->alpha[j].value) / w *
                                                     (tf->alpha[j + 1].alpha - tf->alpha[j].alpha)
                          : tf->alpha[j + 1].alpha;
                break;
            }
        if (k)
            a_hi = a;
        else
            a_lo = a;
    }
    return a_lo > 0 || a_hi > 0;
}

/* The box (voxel indices) of the macro-blocks whose index range tf shows;
 * 0 if there is none (or an entry cannot be read: then the volume). */
static int content_box(const dctvol_info *info, const dctvol_transfer *tf, double lo[3], double hi[3])
{
    uint32_t mb;
    int any = 0, a;
    for (mb = 0; mb < info->mb_total; mb++) {
        dctvol_mb_info mi;
        if (dctvol_mb_info_get(&dec, mb, &mi) != 0)
            return 0;
        if (!tf_shows(tf, mi.vmin, mi.vmax))
            continue;
        for (a = 0; a < 3; a++) {
            if (!any || mi.own_lo[a] < lo[a])
                lo[a] = mi.own_lo[a];
            if (!any || mi.own_hi[a] > hi[a])
                hi[a] = mi.own_hi[a];
        }
        any = 1;
    }
    return any;
}

/* The histogram of the 8^3 blocks' means (dctvol_decode_dc_preview: the DC
 * section only), one bin per value of the type, vmin first: *bins bins of
 * *n blocks in all. NULL when the file has more than BLOCK_HIST_MAX blocks,
 * without memory, or when the DC section cannot be read. */
#define BLOCK_HIST_MAX ((size_t)1 << 24)
static uint32_t *block_hist(const dctvol_info *info, size_t *bins, size_t *n)
{
    uint64_t count = 1;
    int32_t *means;
    uint32_t *hist;
    int a;
    for (a = 0; a < 3; a++)
        count *= (info->dims[a] + 7) / 8;
    if (count > BLOCK_HIST_MAX)
        return NULL;
    *n = (size_t)count;
    *bins = (size_t)((int64_t)info->vmax - info->vmin + 1);
    if ((means = (int32_t *)malloc(*n * sizeof *means)) == NULL || dctvol_decode_dc_preview(&dec, means, *n) != 0) {
        free(means);
        return NULL;
    }
    hist = tool_value_hist(means, *n, info->vmin, info->vmax);
    free(means);
    return hist;
}

/* Otsu's threshold: the bin t that maximizes the between-class variance of
 * {<= t} and {> t} (the first of equal ones). */
static size_t hist_otsu(const uint32_t *hist, size_t bins)
{
    double total = 0, sum = 0, w0 = 0, s0 = 0, best = -1;
    size_t k, t = 0;
    for (k = 0; k < bins; k++) {
        total += hist[k];
        sum += (double)k * hist[k];
    }
    for (k = 0; k < bins; k++) {
        double w1, d;
        w0 += hist[k];
        s0 += (double)k * hist[k];
        w1 = total - w0;
        if (w0 == 0 || w1 == 0)
            continue;
        d = s0 / w0 - (sum - s0) / w1;
        if (w0 * w1 * d * d > best) {
            best = w0 * w1 * d * d;
            t = k;
        }
    }
    return t;
}

/* The automatic MIP window (a MIP transfer function without mip-window):
 * black at the MIP_LO-th percentile of the 8^3 blocks' means (nearest rank),
 * white at the largest macro-block maximum of the index (the brightest a ray
 * can find). Without the blocks' histogram (block_hist), black at the
 * smallest macro-block minimum. 0, or -1 when the index cannot be read (the
 * caller keeps the value range). */
#define MIP_LO 0.5
static int mip_auto_window(const dctvol_info *info, double *lo, double *hi)
{
    uint32_t mb, *hist;
    size_t bins, n;
    int any = 0;
    for (mb = 0; mb < info->mb_total; mb++) {
        dctvol_mb_info mi;
        if (dctvol_mb_info_get(&dec, mb, &mi) != 0)
            return -1;
        if (!any || mi.vmax > *hi)
            *hi = mi.vmax;
        if (!any || mi.vmin < *lo)
            *lo = mi.vmin;
        any = 1;
    }
    if (!any)
        return -1;
    if ((hist = block_hist(info, &bins, &n)) != NULL) {
        *lo = (double)info->vmin + (double)tool_hist_percentile(hist, bins, 0, MIP_LO);
        free(hist);
    }
    if (!(*hi > *lo))
        *hi = *lo + 1;
    return 0;
}

/* The MRI presets from the blocks' histogram (docs/RENDER.md): b, the
 * background (0.5th percentile of the block means), t, Otsu's threshold
 * between the background and the head, and r, the 95th percentile of the
 * blocks above t (white matter on a T1). 0, or -1 without a histogram or
 * when b < t < r fails. */
static int mri_levels(const dctvol_info *info, double *b, double *t, double *r)
{
    size_t bins, n, kt;
    uint32_t *hist = block_hist(info, &bins, &n);
    if (hist == NULL)
        return -1;
    kt = hist_otsu(hist, bins);
    *b = (double)info->vmin + (double)tool_hist_percentile(hist, bins, 0, 0.5);
    *t = (double)info->vmin + (double)kt;
    *r = kt + 1 < bins ? (double)info->vmin + (double)tool_hist_percentile(hist, bins, kt + 1, 95) : *t;
    free(hist);
    return *b < *t && *t < *r ? 0 : -1;
}

/* Share of the image the fitted box spans on its limiting side (a margin of
 * 5% on each side). */
#define FIT_FILL 0.9

/* The camera's right and up rows, in the storage axes. */
static void camera_rows(const dctvol_camera *cam, double rows[3][3])
{
    int a;
    if (cam->use_matrix) {
        for (a = 0; a < 3; a++) {
            rows[0][a] = cam->matrix[a];
            rows[1][a] = cam->matrix[3 + a];
        }
    } else {
        view_rows(cam, rows);
    }
}

/* The pixels per millimetre at which the box (voxel indices), projected
 * along the camera's view, spans FIT_FILL of the image on its limiting side;
 * c[0], c[1]: the projected box's centre across (R) and up (U), millimetres
 * from the volume's centre. 0 for a box that projects to a point. */
static double fit_scale(const dctvol_camera *cam, const dctvol_info *info, const double lo[3], const double hi[3],
                        double c[2])
{
    double rows[3][3], mn[2] = {0, 0}, mx[2] = {0, 0}, sr, su;
    int corner, a, d;
    camera_rows(cam, rows);
    for (corner = 0; corner < 8; corner++) {
        double q[2] = {0, 0};
        for (a = 0; a < 3; a++) {
            const double s = info->spacing[a];
            const double x = ((corner >> a & 1 ? hi[a] : lo[a]) - (info->dims[a] - 1) / 2.0) * s;
            q[0] += x * rows[0][a];
            q[1] += x * rows[1][a];
        }
        for (d = 0; d < 2; d++) {
            if (corner == 0 || q[d] < mn[d])
                mn[d] = q[d];
            if (corner == 0 || q[d] > mx[d])
                mx[d] = q[d];
        }
    }
    for (d = 0; d < 2; d++)
        c[d] = (mn[d] + mx[d]) / 2;
    sr = mx[0] - mn[0] > 1e-9 ? FIT_FILL * cam->width / (mx[0] - mn[0]) : HUGE_VAL;
    su = mx[1] - mn[1] > 1e-9 ? FIT_FILL * cam->height / (mx[1] - mn[1]) : HUGE_VAL;
    sr = sr < su ? sr : su;
    return sr == HUGE_VAL ? 0 : sr;
}

/* Zoom and pan so that the box (voxel indices), as the camera sees it, spans
 * FIT_FILL of the image on its limiting side and sits in the middle (the
 * library frames the volume's bounding sphere: scale = zoom min(W, H) /
 * diagonal, pixel = centre + pan + scale (p - c).R across and - scale
 * (p - c).U down); at most max_scale pixels per millimetre when that is > 0
 * (a turntable keeps the scale of its widest frame); base_zoom and base_pan,
 * the user's, apply on top. */
static void fit_camera(dctvol_camera *cam, const dctvol_info *info, const double lo[3], const double hi[3],
                       double max_scale, float base_zoom, const float base_pan[2])
{
    double dv = 0, c[2], scale;
    int a;
    for (a = 0; a < 3; a++) {
        const double ev = (info->dims[a] - 1) * info->spacing[a];
        dv += ev * ev;
    }
    dv = sqrt(dv);
    scale = fit_scale(cam, info, lo, hi, c);
    if (max_scale > 0 && scale > max_scale)
        scale = max_scale;
    if (!(dv > 0) || !(scale > 0))
        return; /* a point: nothing to fit */
    scale *= base_zoom;
    cam->zoom = (float)(scale * dv / (double)(cam->width < cam->height ? cam->width : cam->height));
    cam->pan[0] = (float)(base_pan[0] - scale * c[0]);
    cam->pan[1] = (float)(base_pan[1] + scale * c[1]);
}

/* The camera of turntable frame k: the first frame's turned by k orbits
 * about the vertical (the patient's superior axis with a patient space). */
static void frame_camera(dctvol_camera *cam, const options *o, long k, int have_patient, const dctvol_geometry *pv)
{
    *cam = o->cam;
    cam->azimuth = (float)fmod((double)o->cam.azimuth + (double)k * o->orbit, 360.0);
    if (have_patient)
        (void)patient_camera(cam, pv); /* orthogonal: checked for the first */
}

/* The volume's rescale and unit: its geometry block, or the input's header;
 * NULL when it has none. */
static const dctvol_geometry *volume_geometry(const char *path, volume *vol, dctvol_geometry *g)
{
    if (vol->is_dcv) {
        int err = dctvol_decoder_geometry(&dec, g);
        if (err) {
            tool_error(path, "%s", dctvol_strerror(err));
            return NULL;
        }
        return vol->info.format_minor ? g : NULL;
    }
    if (vol->in_open && vol->in.has_geom) {
        *g = vol->in.geom;
        return g;
    }
    return NULL;
}

static int load_tf(const options *o, volume *vol, dctvol_transfer *tf)
{
    char msg[300], hu_name[64], gen[512];
    const char *text, *name = o->preset;
    double b, t, r;
    char *buf = NULL;
    size_t len;
    int rc;
    dctvol_geometry gb;
    const dctvol_geometry *g = volume_geometry(o->in_path, vol, &gb);

    if (o->tf_path != NULL) {
        if ((buf = read_text(o->tf_path, &len)) == NULL)
            return -1;
        text = buf;
    } else {
        /* the CT presets in HU for a volume whose values are HU */
        if (g != NULL && strcmp(g->unit, "HU") == 0 && g->slope > 0 &&
            (strcmp(name, "ct-bone") == 0 || strcmp(name, "ct-skin") == 0 || strcmp(name, "ct-bone-skin") == 0)) {
            snprintf(hu_name, sizeof hu_name, "%s-hu", name);
            name = hu_name;
        }
        text = tool_tf_preset(name);
        len = strlen(text);
        if (vol->is_dcv && (strcmp(name, "mri-brain") == 0 || strcmp(name, "mri-head") == 0) &&
            mri_levels(&vol->info, &b, &t, &r) == 0) {
            /* the fraction presets' shapes, placed by the file's histogram: on Colin 27
             * (b, t, r = 0, 44, 114 of 255) they are the fraction presets */
            const double w = r - b;
            if (name[4] == 'b')
                snprintf(gen, sizeof gen,
                         "units value\nalpha %.9g 0\nalpha %.9g 0.18\nalpha %.9g 0.18\nalpha %.9g 0\n"
                         "color %.9g 0.95 0.80 0.70\ncolor %.9g 1.00 0.95 0.90\ngradient off\nshading on\n"
                         "ambient 0.35\ndiffuse 0.65\nspecular 0.2\nshininess 16\n",
                         b + 0.895 * w, b + 0.984 * w, b + 1.051 * w, b + 1.096 * w, b + 0.895 * w, b + 1.051 * w);
            else
                snprintf(gen, sizeof gen,
                         "units value\nalpha %.9g 0\nalpha %.9g 0.9\ncolor %.9g 0.85 0.62 0.50\n"
                         "color %.9g 0.98 0.84 0.72\ngradient on %.9g\nshading on\nambient 0.25\n"
                         "diffuse 0.75\nspecular 0.15\nshininess 12\n",
                         b + 0.5 * (t - b), t, b + 0.5 * (t - b), r, 0.116 * (t - b));
            text = gen;
            len = strlen(gen);
        }
    }
    rc = tool_tf_parse_geom(text, len, vol->info.vmin, vol->info.vmax, g, tf, msg, sizeof msg);
    if (rc != 0)
        tool_error(o->tf_path ? o->tf_path : o->preset, "%s", msg);
    free(buf);
    return rc;
}

/* ---- rendering ------------------------------------------------------------------------ */

/* Where the finished 8-bit rows wait for the PNG writer. */
enum { BAND_NONE, BAND_MEMORY, BAND_FILE };

typedef struct frame {
    uint8_t *img;           /* BAND_MEMORY: width x tile_h x 4, one band of tiles of the
                             * picture; otherwise one row, width x 4 */
    uint16_t *acc;          /* tile_w x tile_h x 4 */
    uint32_t tile_w, tile_h;
    uint32_t tiles;
    int band;               /* BAND_NONE: one tile across, rows finished from acc */
    FILE *spill;            /* BAND_FILE: the band's rows, width x channels bytes each */
    dctvol_tile cur;        /* BAND_NONE: the tile whose rows are being finished */
    uint64_t spill_bytes;   /* written to it */
    dctvol_render_stats st; /* of the whole frame, all tiles */
    double ms;              /* rendering time, PNG writing excluded */
    const struct options *o;
    struct volume *vol;
    unsigned channels;
    dctvol_camera cam;      /* this frame's (the orbit turns it) */
    const dctvol_transfer *tf;
    dctvol_pool *pool;      /* several workers, or NULL: the one-thread loop */
    dctvol_mb_cache *cache; /* or NULL */
    uint64_t cache_bytes;   /* its memory */
    unsigned threads;
} frame;

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

/* Start a frame: one init for all tiles, so the counters add up over them.
 * Prints the error and returns -1 on failure. */
static int frame_init(const options *o, volume *vol, const dctvol_transfer *tf, const dctvol_camera *cam,
                      frame *fr)
{
    int err = dctvol_render_init(&rend, render_info(vol), cam, tf, &o->ro);
    if (err != 0) {
        if (err == DCTVOL_E_TF)
            tool_error(o->tf_path ? o->tf_path : o->preset, "%s", dctvol_strerror(err));
        else
            tool_error(o->in_path, "the renderer rejects the view or the options (--size, "
                                   "--zoom, --step, --view, --dc-approx): %s",
                       dctvol_strerror(err));
        return -1;
    }
    fr->o = o;
    fr->vol = vol;
    fr->cam = *cam;
    fr->tf = tf;
    fr->tiles = 0;
    fr->ms = 0;
    memset(&fr->st, 0, sizeof fr->st);
    if (fr->cache != NULL)
        (void)dctvol_cache_frame(fr->cache);
    return 0;
}

static unsigned convert(const options *o, uint8_t *img, size_t npix);

/* Clear the tile at (x0, y0) of fr->acc and render the volume into it.
 * Prints the error and returns -1 on failure. */
static int render_tile(frame *fr, uint32_t x0, uint32_t y0, dctvol_tile *tile)
{
    const options *o = fr->o;
    volume *vol = fr->vol;
    int err;

    tile->x0 = x0;
    tile->y0 = y0;
    tile->width = o->cam.width - x0 < fr->tile_w ? o->cam.width - x0 : fr->tile_w;
    tile->height = o->cam.height - y0 < fr->tile_h ? o->cam.height - y0 : fr->tile_h;
    tile->stride = fr->tile_w;
    tile->rgba = fr->acc;
    if ((err = dctvol_tile_clear(tile)) != 0) {
        tool_error_code(o->in_path, err);
        return -1;
    }
    if (fr->pool != NULL) {
        /* the workers: the same accumulation buffer as one thread's */
        dctvol_render_stats st;
        err = dctvol_pool_render(fr->pool, render_info(vol), &fr->cam, fr->tf, &o->ro, fr->cache, tile, &st);
        if (err != 0) {
            tool_error_mb(o->in_path, err, dctvol_pool_error_mb(fr->pool));
            return -1;
        }
        fr->st.mb_total = st.mb_total;
        fr->st.mb_rendered += st.mb_rendered;
        fr->st.mb_cached += st.mb_cached;
        fr->st.mb_lod += st.mb_lod;
        fr->st.mb_skipped += st.mb_skipped;
        fr->st.mb_culled += st.mb_culled;
        fr->st.blocks_idct += st.blocks_idct;
        fr->st.blocks_dc += st.blocks_dc;
        fr->st.blocks_skipped += st.blocks_skipped;
        fr->st.samples += st.samples;
        fr->st.bytes_read += st.bytes_read;
        fr->tiles++;
        return 0;
    }
    err = vol->f2       ? dctvol_render_decoded(&rend, &vol->decoded, tile)
          : vol->is_dcv ? dctvol_render_cached(&rend, &dec, fr->cache, tile)
                        : dctvol_render_raw(&rend, &vol->raw, tile);
    if (err != 0) {
        if (vol->is_dcv)
            tool_error_decoder(o->in_path, &dec, err, UINT32_MAX);
        else
            tool_error_code(o->in_path, err);
        return -1;
    }
    fr->tiles++;
    return 0;
}

/* Rows r0..r0+n-1 of the rendered tile as 8-bit RGBA at dst (rows stride
 * bytes apart): the tile finished is a view of those rows only. */
static int finish_rows(frame *fr, const dctvol_tile *tile, uint32_t r0, uint32_t n, uint8_t *dst,
                       size_t stride)
{
    dctvol_tile rows = *tile;
    int err;

    rows.y0 = tile->y0 + r0;
    rows.height = n;
    rows.rgba = tile->rgba + (size_t)r0 * tile->stride * 4;
    if ((err = dctvol_render_finish(&rend, &rows, dst, stride)) != 0) {
        tool_error_code(fr->o->in_path, err);
        return -1;
    }
    return 0;
}

/* The spill file's I/O, all of len bytes at off, or -1 with the error
 * printed. */
static int spill_io(frame *fr, int write, uint8_t *buf, size_t len, uint64_t off)
{
    int fd = fileno(fr->spill);
    while (len > 0) {
        ssize_t n = write ? pwrite(fd, buf, len, (off_t)off) : pread(fd, buf, len, (off_t)off);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0) {
            tool_error(fr->o->out_path, "temporary file of the picture: %s",
                       n < 0 ? strerror(errno) : "short read");
            return -1;
        }
        buf += n;
        len -= (size_t)n;
        off += (uint64_t)n;
        if (write)
            fr->spill_bytes += (uint64_t)n;
    }
    return 0;
}

/* Render the band of tiles whose top row is y0 (several tiles across):
 * each tile finished into its rows of fr->img (BAND_MEMORY) or, a row at a
 * time through fr->img, converted to the output's channels and written to
 * its place in the spill file (BAND_FILE). */
static int render_band(frame *fr, uint32_t y0)
{
    const uint32_t W = fr->o->cam.width;
    const unsigned ch = fr->o->alpha_out ? 4 : 3;
    dctvol_tile tile;
    uint32_t x0, r;

    for (x0 = 0; x0 < W; x0 += fr->tile_w) {
        if (render_tile(fr, x0, y0, &tile) != 0)
            return -1;
        if (fr->band == BAND_MEMORY) {
            if (finish_rows(fr, &tile, 0, tile.height, fr->img + (size_t)x0 * 4, (size_t)W * 4) != 0)
                return -1;
            continue;
        }
        for (r = 0; r < tile.height; r++) {
            if (finish_rows(fr, &tile, r, 1, fr->img, (size_t)tile.width * 4) != 0)
                return -1;
            convert(fr->o, fr->img, tile.width);
            if (spill_io(fr, 1, fr->img, (size_t)tile.width * ch, ((uint64_t)r * W + x0) * ch) != 0)
                return -1;
        }
    }
    return 0;
}

/* tool_png_row_fn: render the band of tiles that holds row y when its first
 * row is asked for, then give its rows one by one, so the picture is never
 * whole in memory. With one tile across the tile is the band, and each row
 * is finished from it on demand. */
static int band_row(void *ctx, uint32_t y, const uint8_t **row)
{
    frame *fr = (frame *)ctx;
    const uint32_t W = fr->o->cam.width, H = fr->o->cam.height;
    const unsigned ch = fr->o->alpha_out ? 4 : 3;
    uint32_t y0 = y / fr->tile_h * fr->tile_h;
    double t0 = now_ms();
    int rc = 0;

    if (y == y0) {
        if (fr->band == BAND_NONE)
            rc = render_tile(fr, 0, y0, &fr->cur);
        else
            rc = render_band(fr, y0);
        if (rc == 0 && fr->band == BAND_MEMORY)
            convert(fr->o, fr->img, (size_t)W * (H - y0 < fr->tile_h ? H - y0 : fr->tile_h));
    }
    if (rc == 0 && fr->band == BAND_NONE) {
        rc = finish_rows(fr, &fr->cur, y - y0, 1, fr->img, (size_t)W * 4);
        if (rc == 0)
            convert(fr->o, fr->img, W);
    }
    if (rc == 0 && fr->band == BAND_FILE)
        rc = spill_io(fr, 0, fr->img, (size_t)W * ch, (uint64_t)(y - y0) * W * ch);
    fr->ms += now_ms() - t0;
    if (rc != 0)
        return -1;
    *row = fr->img + (fr->band == BAND_MEMORY ? (size_t)(y - y0) * W * ch : 0);
    return 0;
}

/* The finished RGBA (colour premultiplied, i.e. over black) as RGB over the
 * background, or as RGBA with straight colour; in place, 3 or 4 channels. */
static unsigned convert(const options *o, uint8_t *img, size_t npix)
{
    size_t p;
    unsigned c;

    if (o->alpha_out) {
        for (p = 0; p < npix; p++) {
            uint8_t *q = img + 4 * p;
            unsigned a = q[3];
            for (c = 0; c < 3; c++) {
                unsigned v = a == 0 ? 0 : (q[c] * 255u + a / 2) / a;
                q[c] = (uint8_t)(v > 255 ? 255 : v);
            }
        }
        return 4;
    }
    for (p = 0; p < npix; p++) {
        const uint8_t *q = img + 4 * p;
        uint8_t *d = img + 3 * p;
        unsigned a = q[3], rgb[3];
        for (c = 0; c < 3; c++) {
            unsigned v = q[c] + ((255u - a) * o->bg[c] + 127) / 255;
            rgb[c] = v > 255 ? 255 : v;
        }
        for (c = 0; c < 3; c++)
            d[c] = (uint8_t)rgb[c];
    }
    return 3;
}

static void print_stats(const options *o, const volume *vol, const frame *fr, long k)
{
    size_t rbytes = sizeof(dctvol_renderer), dbytes = vol->is_dcv ? sizeof(dctvol_decoder) : 0;
    size_t tbytes = (size_t)fr->tile_w * fr->tile_h * 4 * sizeof(uint16_t);
    /* the tool's own state, and one renderer + decoder per worker */
    uint64_t mem = rbytes + dbytes + tbytes + fr->cache_bytes;

    if (fr->pool != NULL)
        mem += (uint64_t)fr->threads * (rbytes + dbytes);
    if (k >= 0) {
        printf("frame: %ld\n", k);
        printf("azimuth: %.6g\n", (double)fr->cam.azimuth);
    }
    printf("input: %s\n", vol->is_dcv ? "dcv" : "raw");
    printf("image: %lux%lu\n", (unsigned long)o->cam.width, (unsigned long)o->cam.height);
    printf("zoom: %.9g\n", (double)fr->cam.zoom);
    printf("pan: %.9g,%.9g\n", (double)fr->cam.pan[0], (double)fr->cam.pan[1]);
    printf("tile: %lux%lu\n", (unsigned long)fr->tile_w, (unsigned long)fr->tile_h);
    printf("tiles: %lu\n", (unsigned long)fr->tiles);
    printf("path: %s\n", o->ro.path == DCTVOL_PATH_FIXED ? "fixed" : "float");
    printf("time_ms: %.3f\n", fr->ms);
    printf("mb_total: %lu\n", (unsigned long)fr->st.mb_total);
    printf("mb_read: %lu\n", (unsigned long)fr->st.mb_rendered);
    printf("mb_rendered: %lu\n", (unsigned long)fr->st.mb_rendered);
    printf("mb_cached: %lu\n", (unsigned long)fr->st.mb_cached);
    printf("lod: %u\n", dctvol_render_lod(&rend));
    printf("mb_lod: %lu\n", (unsigned long)fr->st.mb_lod);
    printf("mb_skipped: %lu\n", (unsigned long)fr->st.mb_skipped);
    printf("mb_culled: %lu\n", (unsigned long)fr->st.mb_culled);
    printf("blocks_idct: %llu\n", (unsigned long long)fr->st.blocks_idct);
    printf("blocks_dc: %llu\n", (unsigned long long)fr->st.blocks_dc);
    printf("blocks_skipped: %llu\n", (unsigned long long)fr->st.blocks_skipped);
    printf("samples: %llu\n", (unsigned long long)fr->st.samples);
    if (vol->f2 && fr->pool == NULL) /* format 2: macro-blocks of the file decoded, and found in a slot */
        printf("f2_decoded: %llu\nf2_slot_hits: %llu\nf2_slots: %lu\n", (unsigned long long)vol->decoded.misses,
               (unsigned long long)vol->decoded.hits, (unsigned long)vol->decoded.slots);
    printf("bytes_read: %llu\n", (unsigned long long)fr->st.bytes_read);
    printf("threads: %u\n", fr->threads);
    printf("renderer_bytes: %lu\n", (unsigned long)rbytes);
    printf("decoder_bytes: %lu\n", (unsigned long)dbytes);
    printf("tile_bytes: %lu\n", (unsigned long)tbytes);
    printf("cache_bytes: %llu\n", (unsigned long long)fr->cache_bytes);
    printf("memory_bytes: %llu\n", (unsigned long long)mem);
    printf("band: %s\n", fr->band == BAND_NONE ? "none" : fr->band == BAND_MEMORY ? "memory" : "file");
    printf("band_bytes: %lu\n", (unsigned long)((size_t)o->cam.width * 4 * (fr->band == BAND_MEMORY ? fr->tile_h : 1)));
    printf("spill_bytes: %llu\n", (unsigned long long)fr->spill_bytes);
    tool_dcv_print_stats(&vol->url, stdout);
}

static int print_preset(int argc, char **argv)
{
    const char *v, *text;
    int i;

    for (i = 1; i < argc; i++) {
        if (tool_opt(argc, argv, &i, "--print-preset", &v)) {
            if ((text = tool_tf_preset(v)) == NULL)
                tool_usage_error("--print-preset", "no preset \"%s\"", v);
            fputs(text, stdout);
            return 1;
        }
    }
    return 0;
}

/* The name of frame k of a turntable: OUT with "-KKKK" before the
 * extension of its last path component (or at its end). malloc'd. */
static char *frame_name(const char *out, long k)
{
    const char *slash = strrchr(out, '/'), *base = slash ? slash + 1 : out, *dot = strrchr(base, '.');
    size_t head = dot && dot != base ? (size_t)(dot - out) : strlen(out), n = strlen(out) + 16;
    char *name = (char *)malloc(n);
    if (name != NULL)
        snprintf(name, n, "%.*s-%04ld%s", (int)head, out, k, out + head);
    return name;
}

/* The workers and the cache the options ask for. Prints the error and
 * returns -1 on failure. */
static int setup_workers(const options *o, volume *vol, frame *fr, dctvol_mb_cache *cache, void **cache_mem)
{
    uint64_t bytes;
    int err;

    fr->threads = tool_threads(o->threads);
    if (fr->threads > 1) {
        dctvol_source src = vol->src;
        /* the HTTP connection takes one request at a time */
        if (vol->is_dcv && vol->url.http != NULL && tool_locked_init(&vol->locked, &vol->url.src, &src) != 0) {
            tool_error(o->in_path, "out of memory");
            return -1;
        }
        /* a format 2 file: the pool's workers decode it into their own slots */
        err = dctvol_pool_new(&fr->pool, vol->is_dcv ? &src : NULL, vol->is_dcv ? NULL : &vol->raw, fr->threads,
                              NULL);
        if (err != 0) {
            tool_error_code(o->in_path, err);
            return -1;
        }
        fr->threads = dctvol_pool_threads(fr->pool);
    }
    if (!vol->is_dcv || vol->f2)
        return 0; /* nothing to decode, nothing to keep (format 2: its slots) */
    if (o->cache >= 0) {
        bytes = (uint64_t)o->cache;
    } else {
        bytes = o->frames > 1 ? dctvol_cache_bytes(&vol->info) : 0;
        bytes = bytes < DEFAULT_CACHE_MAX ? bytes : DEFAULT_CACHE_MAX;
    }
    if (bytes == 0)
        return 0;
    if ((*cache_mem = malloc((size_t)bytes)) == NULL) {
        tool_error("--cache", "out of memory for %llu bytes", (unsigned long long)bytes);
        return -1;
    }
    (void)dctvol_cache_init(cache, *cache_mem, (size_t)bytes);
    fr->cache = cache;
    fr->cache_bytes = bytes;
    return 0;
}

int main(int argc, char **argv)
{
    static options o;
    static volume vol;
    static frame fr;
    static dctvol_mb_cache cache;
    void *cache_mem = NULL;
    dctvol_transfer tf;
    char msg[200];
    size_t npix;
    unsigned channels;
    tool_out out;
    long k;
    dctvol_geometry patient; /* the file's frame, for views in patient space */
    int have_patient = 0, have_fit = 0;
    double fit_lo[3] = {0, 0, 0}, fit_hi[3] = {0, 0, 0}; /* --fit content: the box, voxels */
    double fit_max = 0;                                     /* and the scale of its widest frame */
    float base_zoom, base_pan[2];
    int rc = TOOL_EXIT_FAIL;

    tool_set_name(argv[0]);
    if (tool_wants_help(argc, argv)) {
        usage();
        return 0;
    }
    if (print_preset(argc, argv))
        return tool_stdout_done();
    if (argc < 3 || argv[1][0] == '-' || argv[2][0] == '-')
        tool_usage_error(NULL, "needs an input and an output file");
    parse_options(argc, argv, &o);

    if (open_volume(&o, &vol) != 0 || load_tf(&o, &vol, &tf) != 0)
        goto done;
    {
        /* views about the patient's axes when the file says where they are */
        dctvol_geometry gb;
        const dctvol_geometry *g = volume_geometry(o.in_path, &vol, &gb);
        if (g != NULL && g->space != DCTVOL_SPACE_NONE) {
            patient = gb;
            have_patient = 1;
            if (patient_camera(&o.cam, &patient) != 0) {
                tool_error(o.in_path, "the file's axes are not orthogonal: no camera in patient space");
                goto done;
            }
        } else if (o.view_name != NULL) {
            tool_error(o.in_path, "--view %s needs a file that says where the patient is (a geometry block with "
                                  "space LPS or RAS: dctvol-compress --space, or a NRRD, NIfTI or MetaImage input)",
                       o.view_name);
            goto done;
        }
    }
    base_zoom = o.cam.zoom;
    base_pan[0] = o.cam.pan[0];
    base_pan[1] = o.cam.pan[1];
    if (vol.is_dcv && tf.mode == DCTVOL_MODE_MIP && tf.mip_window[0] == 0 && tf.mip_window[1] == 0) {
        double lo = 0, hi = 0;
        if (mip_auto_window(&vol.info, &lo, &hi) == 0) {
            tf.mip_window[0] = (float)lo;
            tf.mip_window[1] = (float)hi;
        }
    }
    if (o.fit_content && vol.is_dcv && (have_fit = content_box(&vol.info, &tf, fit_lo, fit_hi)) != 0) {
        /* a turntable keeps one scale, its widest frame's, so that it does not pump */
        long f;
        for (f = 0; f < o.frames; f++) {
            dctvol_camera c = o.cam;
            double centre[2], sc;
            if (o.frames > 1)
                frame_camera(&c, &o, f, have_patient, &patient);
            sc = fit_scale(&c, &vol.info, fit_lo, fit_hi, centre);
            if (sc > 0 && (fit_max == 0 || sc < fit_max))
                fit_max = sc;
        }
        fit_camera(&o.cam, &vol.info, fit_lo, fit_hi, fit_max, base_zoom, base_pan);
    }
    {
        /* a one-voxel axis is a slab of no thickness in the sample model
         * (docs/RENDER.md section 2): rays cross it between samples, and the
         * picture would be black but for views along that axis */
        unsigned a;
        for (a = 0; a < 3; a++)
            if (vol.info.dims[a] == 1) {
                tool_error(o.in_path,
                           "the volume is one voxel thick along %c (%lux%lux%lu): rendering needs 2 or more voxels "
                           "on every axis; show it with dctvol-slice",
                           "xyz"[a], (unsigned long)vol.info.dims[0], (unsigned long)vol.info.dims[1],
                           (unsigned long)vol.info.dims[2]);
                goto done;
            }
    }

    /* Check the view before allocating anything (frame_init starts again). */
    if (dctvol_render_init(&rend, render_info(&vol), &o.cam, &tf, &o.ro) != 0) {
        tool_error(o.in_path, "the renderer rejects the view or the options (--size, --zoom, "
                              "--step, --view, --dc-approx)");
        goto done;
    }
    fr.tile_w = o.tile_w ? (o.tile_w < o.cam.width ? o.tile_w : o.cam.width) : o.cam.width;
    fr.tile_h = o.tile_h ? (o.tile_h < o.cam.height ? o.tile_h : o.cam.height) : o.cam.height;
    if (fr.tile_w >= o.cam.width)
        fr.band = BAND_NONE;
    else if (o.spill > 0 || (o.spill == 0 && (uint64_t)o.cam.width * fr.tile_h * 4 > BAND_MEMORY_MAX))
        fr.band = BAND_FILE;
    else
        fr.band = BAND_MEMORY;
    npix = (size_t)o.cam.width * (fr.band == BAND_MEMORY ? fr.tile_h : 1);
    if (fr.band == BAND_FILE && (fr.spill = tmpfile()) == NULL) {
        tool_error(o.out_path, "cannot create a temporary file for the picture: %s", strerror(errno));
        goto done;
    }
    if ((uint64_t)npix * 4 > SIZE_MAX / 2 ||
        (fr.img = (uint8_t *)malloc(npix * 4)) == NULL ||
        (fr.acc = (uint16_t *)malloc((size_t)fr.tile_w * fr.tile_h * 4 * sizeof(uint16_t))) ==
            NULL) {
        tool_error(o.out_path, "out of memory for a %lux%lu picture", (unsigned long)o.cam.width,
                   (unsigned long)o.cam.height);
        goto done;
    }
    if (setup_workers(&o, &vol, &fr, &cache, &cache_mem) != 0)
        goto done;
    fr.channels = o.alpha_out ? 4 : 3;
    channels = fr.channels;

    for (k = 0; k < o.frames; k++) {
        dctvol_camera cam = o.cam;
        char *name = o.frames > 1 ? frame_name(o.out_path, k) : NULL;
        const char *path = o.frames > 1 ? name : o.out_path;
        int w;
        if (o.frames > 1) {
            if (name == NULL) {
                tool_error(o.out_path, "out of memory");
                goto done;
            }
            frame_camera(&cam, &o, k, have_patient, &patient);
            if (have_fit)
                fit_camera(&cam, &vol.info, fit_lo, fit_hi, fit_max, base_zoom, base_pan);
        }
        if (tool_out_open(&out, path) != 0) {
            free(name);
            goto done;
        }
        if (frame_init(&o, &vol, &tf, &cam, &fr) != 0) {
            tool_out_abort(&out);
            free(name);
            goto done;
        }
        w = tool_png_write_rows(out.f, o.cam.width, o.cam.height, channels, band_row, &fr, msg, sizeof msg);
        /* one renderer: its counters add up over the tiles */
        if (w == 0 && fr.pool == NULL)
            w = dctvol_render_get_stats(&rend, &fr.st) == 0 ? 0 : -2;
        if (w != 0) {
            if (w == -1)
                tool_error(path, "%s", msg);
            tool_out_abort(&out);
            free(name);
            goto done;
        }
        w = tool_out_commit(&out); /* out holds path */
        free(name);
        if (w != 0)
            goto done;
        if (o.stats) {
            print_stats(&o, &vol, &fr, o.frames > 1 ? k : -1);
            if (fflush(stdout) != 0) {
                tool_error(NULL, "cannot write the statistics");
                goto done;
            }
        }
    }
    rc = 0;

done:
    free(fr.img);
    free(fr.acc);
    if (fr.spill != NULL)
        fclose(fr.spill);
    dctvol_pool_free(fr.pool);
    free(cache_mem);
    close_volume(&vol);
    return rc;
}
