/*
 * fuzz_open.c - open and validate a .dcv held in memory, then the queries
 * dctvol-info makes: the header information and every index entry.
 *
 * Input: a .dcv file as it is. It is opened three ways (length known with
 * and without caller limits, length not told) through fuzz_mem_read, and
 * once through the library's own memory reader; then, with its CRCs
 * recomputed (fuzz_fix_crcs), once more, so that the checks behind the
 * checksums are reached. The geometry block and the residual layer's header
 * are read on every file that opens.
 */
#include "fuzz_common.h"

static dctvol_decoder dec;
static uint8_t fixed[FUZZ_MAX_INPUT];

/* What dctvol-info prints, checked against the partition of docs/FORMAT.md. */
static void walk_index(dctvol_decoder *d, const dctvol_info *h)
{
    uint64_t dc_sum = 0, ac_sum = 0;
    uint32_t mb, n = h->mb_total < FUZZ_OPEN_MAX_MB ? h->mb_total : FUZZ_OPEN_MAX_MB;
    int err;

    for (mb = 0; mb < n; mb++) {
        dctvol_mb_info m;
        unsigned a;
        err = dctvol_mb_info_get(d, mb, &m);
        fuzz_check_error(err);
        if (err) {
            FUZZ_CHECK(dctvol_decoder_error_mb(d) == mb);
            continue;
        }
        for (a = 0; a < 3; a++) {
            FUZZ_CHECK(m.pos[a] < h->mb_count[a]);
            FUZZ_CHECK(m.origin[a] == dctvol_part_origin(m.pos[a], dctvol_info_overlap(h)));
            FUZZ_CHECK(m.size[a] % 8 == 0 && m.size[a] >= 8 && m.size[a] <= 32);
            FUZZ_CHECK(m.own_lo[a] <= m.own_hi[a] && m.own_hi[a] < h->dims[a]);
            FUZZ_CHECK(m.own_lo[a] >= m.origin[a] && m.own_hi[a] < m.origin[a] + m.size[a]);
        }
        FUZZ_CHECK(dctvol_mb_index(d, m.pos[0], m.pos[1], m.pos[2]) == mb);
        FUZZ_CHECK(m.blocks == m.size[0] / 8 * (m.size[1] / 8) * (m.size[2] / 8));
        FUZZ_CHECK(m.vmin <= m.vmax && m.vmin >= h->vmin && m.vmax <= h->vmax);
        FUZZ_CHECK(m.dc_size >= 1 && m.ac_size >= 1);
        FUZZ_CHECK(m.dc_offset >= h->dc_offset && m.dc_offset + m.dc_size <= h->dc_offset + h->dc_size);
        FUZZ_CHECK(m.ac_offset >= h->ac_offset && m.ac_offset + m.ac_size <= h->ac_offset + h->ac_size);
        dc_sum += m.dc_size;
        ac_sum += m.ac_size;
    }
    (void)dc_sum;
    (void)ac_sum;
    /* past the end */
    {
        dctvol_mb_info m;
        FUZZ_CHECK(dctvol_mb_info_get(d, h->mb_total, &m) == DCTVOL_E_MB);
        FUZZ_CHECK(dctvol_mb_info_get(d, 0, NULL) == DCTVOL_E_ARG);
    }
}

static void check_info(const dctvol_info *h, size_t size)
{
    unsigned a;
    uint64_t total = 1;
    FUZZ_CHECK(h->type >= DCTVOL_U8 && h->type <= DCTVOL_I16);
    FUZZ_CHECK(h->bits >= 1 && h->bits <= (h->type == DCTVOL_U8 ? 8u : 16u));
    FUZZ_CHECK(h->vmin < h->vmax || h->bits == 1);
    for (a = 0; a < 3; a++) {
        FUZZ_CHECK(h->dims[a] >= 1 && h->dims[a] <= DCTVOL_MAX_DIM);
        FUZZ_CHECK(h->mb_count[a] == dctvol_part_count(h->dims[a], dctvol_info_overlap(h)));
        FUZZ_CHECK(h->spacing[a] > 0);
        total *= h->mb_count[a];
    }
    FUZZ_CHECK(total == h->mb_total);
    FUZZ_CHECK(h->format_major >= DCTVOL_FORMAT_MAJOR && h->format_major <= DCTVOL_FORMAT_MAJOR_MAX);
    FUZZ_CHECK(h->file_size <= size);
    FUZZ_CHECK(h->index_offset < h->dc_offset && h->dc_offset + h->dc_size == h->ac_offset);
    FUZZ_CHECK(h->ac_offset + h->ac_size == h->file_size);
    FUZZ_CHECK(h->dc_size >= h->mb_total && h->ac_size >= h->mb_total);
}

static void one_file(const uint8_t *data, size_t size)
{
    static const dctvol_limits lim_tight = {1u << 16, 1u << 16};
    dctvol_limits lim;
    dctvol_source src;
    dctvol_mem_reader mr;
    fuzz_mem m;
    dctvol_info h;
    int err, e2, e3;

    /* length known, limits that let the caps through */
    fuzz_source(&src, &m, data, size, 1);
    lim.max_voxels = FUZZ_MAX_VOXELS;
    lim.max_file_size = size;
    err = dctvol_decoder_open(&dec, &src, &lim);
    fuzz_check_error(err);
    if (err == 0) {
        FUZZ_CHECK(dctvol_decoder_info(&dec, &h) == 0);
        check_info(&h, size);
        FUZZ_CHECK(dctvol_decoder_set_idct(&dec, 2) == DCTVOL_E_ARG);
        FUZZ_CHECK(dctvol_decoder_set_idct(&dec, DCTVOL_IDCT_FAST) == 0);
        FUZZ_CHECK(dctvol_decoder_info(&dec, NULL) == DCTVOL_E_ARG);
        walk_index(&dec, &h);
        FUZZ_CHECK(dctvol_decoder_bytes_read(&dec) > 0);
        {
            /* the geometry block (format 1.1): a checked one, or a known error */
            dctvol_geometry g;
            const int eg = dctvol_decoder_geometry(&dec, &g);
            FUZZ_CHECK(eg == 0 || eg == DCTVOL_E_EOF || eg == DCTVOL_E_GEOMETRY || eg == DCTVOL_E_TRAILING);
            FUZZ_CHECK(h.format_minor != 0 || eg == 0);
            FUZZ_CHECK(eg != DCTVOL_E_TRAILING || h.format_minor == 1);
            if (eg == 0)
                FUZZ_CHECK(dctvol_geometry_check(&g) == 0);
            FUZZ_CHECK(dctvol_decoder_info(&dec, &h) == 0); /* still usable */
        }
        {
            /* the residual layer's header (format 1.2): checked, or a known error */
            dctvol_residual res;
            const int er = dctvol_decoder_residual(&dec, &res);
            FUZZ_CHECK(er == 0 || er == DCTVOL_E_EOF || er == DCTVOL_E_GEOMETRY || er == DCTVOL_E_RESIDUAL ||
                       er == DCTVOL_E_TRAILING);
            FUZZ_CHECK(er != 0 || res.present == (h.format_minor >= 2));
            if (er == 0 && res.present)
                FUZZ_CHECK(res.max_error <= DCTVOL_MAX_ERROR_MAX && res.data_offset + res.data_size <= size);
            FUZZ_CHECK(dctvol_decoder_info(&dec, &h) == 0);
        }
    } else {
        dctvol_info tmp;
        dctvol_mb_info mi;
        FUZZ_CHECK(dctvol_decoder_info(&dec, &tmp) == DCTVOL_E_STATE);
        FUZZ_CHECK(dctvol_mb_info_get(&dec, 0, &mi) == DCTVOL_E_STATE);
    }

    /* tight caller limits: the same verdict, or DCTVOL_E_LIMIT */
    fuzz_source(&src, &m, data, size, 1);
    e2 = dctvol_decoder_open(&dec, &src, &lim_tight);
    fuzz_check_error(e2);
    FUZZ_CHECK(e2 == err || e2 == DCTVOL_E_LIMIT || (err == DCTVOL_E_LIMIT && e2 != 0));

    /* length not told: the reads themselves must meet the end */
    fuzz_source(&src, &m, data, size, 0);
    e3 = dctvol_decoder_open(&dec, &src, NULL);
    fuzz_check_error(e3);
    if (e3 == 0) {
        FUZZ_CHECK(dctvol_decoder_info(&dec, &h) == 0);
        walk_index(&dec, &h);
    }

    /* the library's memory reader, no limits */
    dctvol_source_memory(&src, &mr, data, size);
    e3 = dctvol_decoder_open(&dec, &src, NULL);
    fuzz_check_error(e3);
    FUZZ_CHECK(e3 == err || err == DCTVOL_E_LIMIT);
    if (e3 == 0 && err != 0) {
        FUZZ_CHECK(dctvol_decoder_info(&dec, &h) == 0);
        check_info(&h, size);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > FUZZ_MAX_INPUT)
        return 0;
    one_file(data, size);
    if (fuzz_fix_crcs(data, size, fixed, sizeof fixed))
        one_file(fixed, size);
    return 0;
}
