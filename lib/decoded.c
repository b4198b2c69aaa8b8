/*
 * decoded.c - a decoded volume as positional bytes (dctvol_decoded_read):
 * what dctvol-decompress writes, each voxel from the macro-block that owns
 * it in the file's partition (docs/FORMAT.md section 3), macro-blocks
 * decoded on demand into caller-owned slots and replaced least recently
 * used first. Integer copies only; the voxels are the decoder's, bit for
 * bit (the normative transform of FORMAT.md section 6.1, or the residual
 * layer's exact values).
 *
 * A slot is a 16-byte header (macro-block number + 1, 0 for empty; its
 * last use) and the macro-block's 32^3 voxels as dctvol_decode_mb writes
 * them (host order, 32-voxel rows).
 */
#include <string.h>

#include "internal.h"

#define DECODED_MAGIC 0x44454344u /* "DCED" */

static uint8_t *slot_at(const dctvol_decoded *d, uint32_t s)
{
    return d->mem + (size_t)s * DCTVOL_DECODED_SLOT;
}

static uint32_t slot_mb1(const uint8_t *slot)
{
    uint32_t v;
    memcpy(&v, slot, 4);
    return v;
}

static void slot_set(uint8_t *slot, uint32_t mb1, uint64_t tick)
{
    memcpy(slot, &mb1, 4);
    memcpy(slot + 8, &tick, 8);
}

int dctvol_decoded_init(dctvol_decoded *d, dctvol_decoder *dec, const dctvol_residual *res, void *mem,
                        size_t mem_size)
{
    uint32_t s;
    int r;
    if (!d || !dec || !mem || ((uintptr_t)mem & 15u) != 0)
        return DCTVOL_E_ARG;
    memset(d, 0, sizeof *d);
    if ((r = dctvol_decoder_info(dec, &d->info)) != 0)
        return r;
    if (mem_size < DCTVOL_DECODED_SLOT)
        return DCTVOL_E_NOMEM;
    d->dec = dec;
    d->res = res && res->present ? res : NULL;
    d->mem = (uint8_t *)mem;
    d->slots = mem_size / DCTVOL_DECODED_SLOT > UINT32_MAX ? UINT32_MAX : (uint32_t)(mem_size / DCTVOL_DECODED_SLOT);
    d->size = (uint64_t)d->info.dims[0] * d->info.dims[1] * d->info.dims[2] * (d->info.type == DCTVOL_U8 ? 1u : 2u);
    for (s = 0; s < d->slots; s++)
        slot_set(slot_at(d, s), 0, 0);
    d->magic = DECODED_MAGIC;
    return 0;
}

uint32_t dctvol_decoded_slots(const dctvol_info *in)
{
    uint32_t m;
    if (!in)
        return 0;
    m = in->mb_count[0] > in->mb_count[1] ? in->mb_count[0] : in->mb_count[1];
    m = in->mb_count[2] > m ? in->mb_count[2] : m;
    return m < (DCTVOL_DECODED_SLOTS_MAX - 8) / 4 ? 4 * m + 8 : DCTVOL_DECODED_SLOTS_MAX;
}

/* The slot holding macro-block mb, decoded if it was not there. */
static int get_slot(dctvol_decoded *d, uint32_t mb, uint32_t *out)
{
    uint32_t s, victim = 0;
    uint64_t oldest = UINT64_MAX, t;
    uint8_t *slot;
    int r;
    d->tick++;
    if (slot_mb1(slot_at(d, d->last)) == mb + 1u) {
        s = d->last;
        d->hits++;
    } else if (slot_mb1(slot_at(d, d->prev)) == mb + 1u) {
        s = d->prev; /* a row crossing a face of the file's macro-blocks goes back and forth */
        d->hits++;
    } else {
        for (s = 0; s < d->slots; s++) {
            slot = slot_at(d, s);
            if (slot_mb1(slot) == mb + 1u)
                break;
            memcpy(&t, slot + 8, 8);
            if (t < oldest) {
                oldest = t;
                victim = s;
            }
        }
        if (s == d->slots) {
            slot = slot_at(d, victim);
            slot_set(slot, 0, 0); /* empty until decoded */
            r = d->res ? dctvol_decode_mb_exact(d->dec, d->res, mb, slot + 16, DCTVOL_MB_VOXELS * 2)
                       : dctvol_decode_mb(d->dec, mb, slot + 16, DCTVOL_MB_VOXELS * 2);
            if (r)
                return r;
            d->misses++;
            s = victim;
        } else {
            d->hits++;
        }
    }
    slot = slot_at(d, s);
    slot_set(slot, mb + 1u, d->tick);
    if (s != d->last) {
        d->prev = d->last;
        d->last = s;
    }
    *out = s;
    return 0;
}

int dctvol_decoded_range(dctvol_decoded *d, const uint32_t lo[3], const uint32_t hi[3], int32_t *vmin,
                         int32_t *vmax)
{
    uint32_t i0[3], i1[3], p[3], r;
    unsigned a, ov;
    int any = 0, err;
    if (!d || d->magic != DECODED_MAGIC || !lo || !hi || !vmin || !vmax)
        return DCTVOL_E_ARG;
    ov = dctvol_info_overlap(&d->info);
    for (a = 0; a < 3; a++) {
        if (lo[a] > hi[a] || hi[a] >= d->info.dims[a])
            return DCTVOL_E_ARG;
        dctvol_part_owner(d->info.dims[a], lo[a], ov, &i0[a], &r);
        dctvol_part_owner(d->info.dims[a], hi[a], ov, &i1[a], &r);
    }
    for (p[2] = i0[2]; p[2] <= i1[2]; p[2]++)
        for (p[1] = i0[1]; p[1] <= i1[1]; p[1]++)
            for (p[0] = i0[0]; p[0] <= i1[0]; p[0]++) {
                dctvol_mb_info mi;
                if ((err = dctvol_mb_info_get(d->dec, (p[2] * d->info.mb_count[1] + p[1]) * d->info.mb_count[0] + p[0],
                                              &mi)) != 0)
                    return err;
                if (!any || mi.vmin < *vmin)
                    *vmin = mi.vmin;
                if (!any || mi.vmax > *vmax)
                    *vmax = mi.vmax;
                any = 1;
            }
    return 0;
}

int dctvol_decoded_read(void *ctx, uint64_t offset, void *dst, size_t len)
{
    dctvol_decoded *d = (dctvol_decoded *)ctx;
    const unsigned bpv = d && d->info.type == DCTVOL_U8 ? 1u : 2u;
    uint8_t *out = (uint8_t *)dst;
    uint64_t v, vend;
    unsigned ov;
    if (!d || d->magic != DECODED_MAGIC || (!dst && len))
        return DCTVOL_E_ARG;
    if (offset > d->size || len > d->size - offset)
        return DCTVOL_E_EOF;
    if (len == 0)
        return 0;
    ov = dctvol_info_overlap(&d->info);
    v = offset / bpv;
    vend = (offset + len + bpv - 1) / bpv; /* voxels touched, exclusive */
    while (v < vend) {
        const uint32_t X = d->info.dims[0], Y = d->info.dims[1];
        const uint32_t x = (uint32_t)(v % X), y = (uint32_t)(v / X % Y), z = (uint32_t)(v / X / Y);
        uint32_t ix, iy, iz, lx, ly, lz, lo, hi, n, s, k;
        const uint8_t *src;
        int r;
        dctvol_part_owner(X, x, ov, &ix, &lx);
        dctvol_part_owner(Y, y, ov, &iy, &ly);
        dctvol_part_owner(d->info.dims[2], z, ov, &iz, &lz);
        /* the run of this row that macro-block owns */
        dctvol_part_owned(X, ix, ov, &lo, &hi);
        n = hi - x + 1;
        if ((uint64_t)n > vend - v)
            n = (uint32_t)(vend - v);
        if ((r = get_slot(d, (iz * d->info.mb_count[1] + iy) * d->info.mb_count[0] + ix, &s)) != 0)
            return r;
        src = slot_at(d, s) + 16 + (((size_t)lz * DCTVOL_MB + ly) * DCTVOL_MB + lx) * bpv;
        if (v * bpv >= offset && (v + n) * bpv <= offset + len) {
            /* whole voxels: the common case, a row's run at once */
            uint8_t *o = out + (v * bpv - offset);
            if (bpv == 1) {
                memcpy(o, src, n);
            } else {
                for (k = 0; k < n; k++) {
                    uint16_t u;
                    memcpy(&u, src + 2 * (size_t)k, 2);
                    o[2 * (size_t)k] = (uint8_t)(u & 0xffu);
                    o[2 * (size_t)k + 1] = (uint8_t)(u >> 8);
                }
            }
            v += n;
            continue;
        }
        for (k = 0; k < n; k++) {
            uint8_t b[2];
            uint64_t at = (v + k) * bpv; /* the voxel's first byte in the volume */
            unsigned j;
            if (bpv == 1) {
                b[0] = src[k];
            } else {
                uint16_t u;
                memcpy(&u, src + 2 * (size_t)k, 2);
                b[0] = (uint8_t)(u & 0xffu); /* little-endian whatever the host */
                b[1] = (uint8_t)(u >> 8);
            }
            for (j = 0; j < bpv; j++)
                if (at + j >= offset && at + j < offset + len)
                    out[at + j - offset] = b[j];
        }
        v += n;
    }
    return 0;
}
