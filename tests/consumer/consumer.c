/*
 * consumer.c - a program outside the source tree using the installed
 * libdctvol (tests/test_install.sh builds it against the shared library,
 * the static one, and as C++ through consumer.cpp). It must really use the
 * library: encode a volume to memory (and again on two threads: the same
 * bytes), decode it back through a memory and a
 * FILE* source and check every voxel, render it with the fixed-point path
 * and check the picture against an independent expectation and against a
 * render of the uncompressed volume.
 *
 * Written in the common subset of C99 and C++11 (casts on malloc, no
 * designated initializers, memset instead of {0}), so that consumer.cpp can
 * include it. Exit status 0 when every check passes; one line per failure.
 */
#include <dctvol.h>
#include <dctvol_render.h>
#include <dctvol_stdio.h>
#include <dctvol_thread.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NX 40
#define NY 36
#define NZ 30
#define IMG 48
#define BG 10     /* background value */
#define CUBE 200  /* value inside the cube */

static int failures;

static void check(int cond, const char *what)
{
    if (!cond) {
        printf("consumer: FAIL %s\n", what);
        failures++;
    }
}

static int in_cube(unsigned x, unsigned y, unsigned z)
{
    return x >= 12 && x < 28 && y >= 10 && y < 26 && z >= 8 && z < 22;
}

/* The decoder and renderer are large fixed-size states: keep them static. */
static dctvol_decoder dec, fdec;
static dctvol_renderer ren;

/* Render the volume (dec != NULL: the .dcv; else raw) as a MIP, fixed path. */
static int render(const dctvol_info *info, dctvol_decoder *d, const dctvol_raw_volume *raw, unsigned path,
                  uint8_t *rgba8)
{
    dctvol_camera cam;
    dctvol_transfer tf;
    dctvol_render_opts opts;
    dctvol_tile tile;
    static uint16_t acc[IMG * IMG * 4];
    int rc;

    memset(&cam, 0, sizeof cam);
    cam.azimuth = 0;
    cam.elevation = 0;
    cam.width = IMG;
    cam.height = IMG;
    memset(&tf, 0, sizeof tf);
    tf.mode = DCTVOL_MODE_MIP;
    tf.nalpha = 1;
    tf.alpha[0].alpha = 1;
    tf.ncolor = 1;
    tf.color[0].rgb[0] = tf.color[0].rgb[1] = tf.color[0].rgb[2] = 1;
    memset(&opts, 0, sizeof opts);
    opts.path = path;
    memset(&tile, 0, sizeof tile);
    tile.width = IMG;
    tile.height = IMG;
    tile.rgba = acc;
    rc = dctvol_render_init(&ren, info, &cam, &tf, &opts);
    if (rc == 0)
        rc = dctvol_tile_clear(&tile);
    if (rc == 0)
        rc = d ? dctvol_render(&ren, d, &tile) : dctvol_render_raw(&ren, raw, &tile);
    if (rc == 0)
        rc = dctvol_render_finish(&ren, &tile, rgba8, IMG * 4);
    return rc;
}

int main(void)
{
    static uint8_t vol[NX * NY * NZ], mb[DCTVOL_MB_VOXELS];
    static uint8_t img_dcv[IMG * IMG * 4], img_raw[IMG * IMG * 4];
    dctvol_enc_params p;
    dctvol_encoder_io io;
    dctvol_enc_stats st;
    dctvol_mem_volume mv;
    dctvol_mem_writer w;
    dctvol_mem_reader mr;
    dctvol_source src, fsrc;
    dctvol_info info, finfo, rinfo;
    dctvol_raw_volume raw;
    void *work;
    uint64_t owned = 0;
    unsigned x, y, z, maxerr = 0, maxdiff = 0;
    unsigned long sumdiff = 0, fsum;
    uint32_t m;
    FILE *f;
    int rc, c;

    check(dctvol_version() == DCTVOL_VERSION_NUMBER, "library version equals the header's");
    check(strcmp(dctvol_strerror(DCTVOL_OK), dctvol_strerror(DCTVOL_E_ARG)) != 0, "strerror names codes");

    for (z = 0; z < NZ; z++)
        for (y = 0; y < NY; y++)
            for (x = 0; x < NX; x++)
                vol[(z * NY + y) * NX + x] = (uint8_t)(in_cube(x, y, z) ? CUBE : BG);

    /* Encode to memory. */
    memset(&p, 0, sizeof p);
    p.dims[0] = NX;
    p.dims[1] = NY;
    p.dims[2] = NZ;
    p.type = DCTVOL_U8;
    p.scale = 1;
    memset(&mv, 0, sizeof mv);
    mv.voxels = vol;
    mv.dims[0] = NX;
    mv.dims[1] = NY;
    mv.dims[2] = NZ;
    mv.type = DCTVOL_U8;
    memset(&w, 0, sizeof w);
    w.capacity = (size_t)dctvol_compress_bound(&p);
    w.data = (uint8_t *)malloc(w.capacity);
    work = malloc(dctvol_encoder_workspace_size(&p));
    if (!w.data || !work) {
        printf("consumer: FAIL out of memory\n");
        return 1;
    }
    memset(&io, 0, sizeof io);
    io.in_ctx = &mv;
    io.read_slices = dctvol_mem_read_slices;
    io.out_ctx = &w;
    io.write = dctvol_mem_write;
    io.workspace = work;
    io.workspace_size = dctvol_encoder_workspace_size(&p);
    rc = dctvol_encode(&p, &io, &st);
    check(rc == 0, "dctvol_encode");
    if (rc != 0) {
        printf("consumer: encode: %s\n", dctvol_strerror(rc));
        return 1;
    }
    check(st.file_size == w.size && st.file_size < sizeof vol, "encoded size is the writer's and compresses");

    /* The parallel encoder (dctvol_thread.h): the same file. */
    {
        dctvol_mem_writer w2;
        dctvol_encoder_io io2 = io;
        dctvol_enc_stats st2;
        size_t need = dctvol_encoder_workspace_size_mt(&p, 2);
        void *work2 = malloc(need);
        memset(&w2, 0, sizeof w2);
        w2.capacity = w.capacity;
        w2.data = (uint8_t *)malloc(w2.capacity);
        check(need > 0 && work2 && w2.data, "workspace of the parallel encoder");
        if (work2 && w2.data) {
            io2.out_ctx = &w2;
            io2.workspace = work2;
            io2.workspace_size = need;
            rc = dctvol_encode_mt(&p, &io2, 2, &st2);
            check(rc == 0 && w2.size == w.size && memcmp(w2.data, w.data, w.size) == 0 &&
                      memcmp(&st2, &st, sizeof st) == 0,
                  "dctvol_encode_mt on 2 threads: the same bytes and statistics");
            check(dctvol_cpu_count() >= 1, "dctvol_cpu_count");
        }
        free(work2);
        free(w2.data);
    }

    /* Decode every macro-block; each voxel is owned by exactly one. */
    dctvol_source_memory(&src, &mr, w.data, w.size);
    rc = dctvol_decoder_open(&dec, &src, NULL);
    check(rc == 0, "dctvol_decoder_open (memory)");
    if (rc != 0)
        return 1;
    check(dctvol_decoder_info(&dec, &info) == 0 && info.dims[0] == NX && info.dims[1] == NY &&
              info.dims[2] == NZ && info.type == DCTVOL_U8 && info.bits == 8,
          "header dims and type");
    for (m = 0; m < info.mb_total; m++) {
        dctvol_mb_info mi;
        if (dctvol_mb_info_get(&dec, m, &mi) != 0 || dctvol_decode_mb(&dec, m, mb, sizeof mb) != 0) {
            check(0, "decode a macro-block");
            break;
        }
        for (z = mi.own_lo[2]; z <= mi.own_hi[2]; z++)
            for (y = mi.own_lo[1]; y <= mi.own_hi[1]; y++)
                for (x = mi.own_lo[0]; x <= mi.own_hi[0]; x++) {
                    unsigned lx = x - mi.origin[0], ly = y - mi.origin[1], lz = z - mi.origin[2];
                    int d = (int)mb[(lz * 32 + ly) * 32 + lx] - (int)vol[(z * NY + y) * NX + x];
                    unsigned e = (unsigned)(d < 0 ? -d : d);
                    if (e > maxerr)
                        maxerr = e;
                    owned++;
                }
    }
    check(owned == (uint64_t)NX * NY * NZ, "macro-blocks own every voxel once");
    check(maxerr == st.max_err, "decoded error equals the encoder's measurement");
    check(maxerr <= 12, "decoded within 12 of the original at scale 1");

    /* The same file through a FILE* source (dctvol_stdio.h). */
    f = tmpfile();
    check(f != NULL && fwrite(w.data, 1, w.size, f) == w.size && fflush(f) == 0, "write a temporary file");
    if (f) {
        static uint8_t mb2[DCTVOL_MB_VOXELS];
        check(dctvol_source_file(&fsrc, f) == 0 && fsrc.size == w.size, "dctvol_source_file");
        check(dctvol_decoder_open(&fdec, &fsrc, NULL) == 0 && dctvol_decoder_info(&fdec, &finfo) == 0 &&
                  finfo.mb_total == info.mb_total,
              "dctvol_decoder_open (FILE*)");
        m = info.mb_total - 1;
        memset(mb, 0, sizeof mb); /* only the macro-block's size is written */
        check(dctvol_decode_mb(&fdec, m, mb2, sizeof mb2) == 0 && dctvol_decode_mb(&dec, m, mb, sizeof mb) == 0 &&
                  memcmp(mb, mb2, sizeof mb) == 0,
              "FILE* and memory sources decode the same");
        fclose(f);
    }

    /* Render the .dcv and the original with the fixed path. */
    memset(&raw, 0, sizeof raw);
    dctvol_source_memory(&raw.src, &mr, vol, sizeof vol);
    raw.dims[0] = NX;
    raw.dims[1] = NY;
    raw.dims[2] = NZ;
    raw.type = DCTVOL_U8;
    raw.bits = 8;
    check(dctvol_raw_info(&raw, &rinfo) == 0, "dctvol_raw_info");
    rc = render(&rinfo, NULL, &raw, DCTVOL_PATH_FIXED, img_raw);
    check(rc == 0, "render the original");
    /* The .dcv render needs the memory reader of the file again. */
    dctvol_source_memory(&src, &mr, w.data, w.size);
    check(dctvol_decoder_open(&dec, &src, NULL) == 0, "reopen");
    rc = render(&info, &dec, NULL, DCTVOL_PATH_FIXED, img_dcv);
    check(rc == 0, "render the .dcv (fixed path)");
    /* Independent expectation: a ray through the centre meets the cube, whose
     * value maps to grey CUBE in the MIP window 0..255; the image corner lies
     * outside the volume's circumscribed circle (the view fits it), so no ray. */
    c = ((IMG / 2) * IMG + IMG / 2) * 4;
    check(img_raw[c + 3] == 255 && img_raw[c] >= CUBE - 2 && img_raw[c] <= CUBE + 2, "original: centre is the cube");
    check(img_raw[3] == 0 && img_dcv[3] == 0, "corner pixel is empty");
    check(img_dcv[c + 3] == 255 && img_dcv[c] + 12 >= CUBE && img_dcv[c] <= CUBE + 12, ".dcv: centre is the cube");
    for (c = 0; c < IMG * IMG * 4; c++) {
        unsigned d = (unsigned)abs((int)img_dcv[c] - (int)img_raw[c]);
        sumdiff += d;
        if (d > maxdiff)
            maxdiff = d;
    }
    check(sumdiff <= 2ul * IMG * IMG * 4, "mean difference of the renders <= 2");
    /* The installed library is the default configuration (not DCTVOL_NO_FLOAT):
     * the float path exists and agrees with the fixed one. */
    check(dctvol_decoder_open(&dec, &src, NULL) == 0, "reopen");
    rc = render(&info, &dec, NULL, DCTVOL_PATH_FLOAT, img_raw);
    check(rc == 0, "render the .dcv (float path)");
    for (c = 0, fsum = 0; c < IMG * IMG * 4; c++)
        fsum += (unsigned long)abs((int)img_dcv[c] - (int)img_raw[c]);
    check(fsum <= 2ul * IMG * IMG * 4, "float and fixed renders agree (mean difference <= 2)");

    printf("consumer: libdctvol %s, %ux%ux%u u8 -> %lu bytes, max error %u, %u macro-blocks, "
           "render max diff %u mean %.3f: %s\n",
           DCTVOL_VERSION_STRING, NX, NY, NZ, (unsigned long)w.size, maxerr, (unsigned)info.mb_total, maxdiff,
           (double)sumdiff / (IMG * IMG * 4), failures ? "FAILED" : "ok");
    free(work);
    free(w.data);
    return failures ? 1 : 0;
}
