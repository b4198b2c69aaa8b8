/*
 * cache.c - frame reuse: a cache of decoded macro-blocks in caller memory
 * (dctvol_render.h, "frame reuse").
 *
 * What it holds: per macro-block its index entry, the transform-domain
 * statistics of its 8^3 blocks and their voxels as the renderer uses them
 * (value - vmin, 16 bits), one block per chunk of DCTVOL__CACHE_CHUNK bytes
 * (512 voxels, then the block's dctvol_block_stats), and a mask of the
 * blocks that hold decoded voxels (the others were filled with their mean
 * by the frame that decoded it). Nothing here interprets the voxels: the
 * renderer (render.c) decides whether an entry serves a frame and copies
 * blocks in and out, so a frame from the cache is the same picture as one
 * decoded again. Paper: this is the "model only what a scene requires" of
 * Section V applied across frames; the paper decodes every frame.
 *
 * An entry may hold no block: the index entry of a macro-block that a
 * frame skipped, so that later frames need not read it again (a round trip
 * each over HTTP).
 *
 * Layout of the caller's memory, in this order, all computed at init:
 * chunks, the chunks' free-list links, entries, and a hash table from
 * macro-block number to entry (open addressing, linear probing, removals
 * by backward shift, so that no tombstone builds up). Entries are on a
 * doubly linked least-recently-used list. Replacement takes the least
 * recently used entry that is not pinned (being copied by a renderer) and
 * was not used in the current frame (epoch), so that a working set larger
 * than the budget keeps a stable part instead of cycling (LRU alone would
 * keep nothing of a turntable larger than the cache).
 *
 * Threads: every change of the tables happens between the lock callbacks
 * (when set); the copies into and out of a chunk happen outside them, the
 * entry pinned meanwhile. No allocation, no global state.
 */
#include <string.h>

#include "internal.h"
#include "render_internal.h"

#define CACHE_MAGIC 0x43424d43u /* "CMBC" */
#define NONE DCTVOL__CACHE_NONE

enum { ENT_FREE = 0, ENT_FILLING = 1, ENT_READY = 2 };

typedef struct entry {
    uint32_t mb;
    uint32_t first;       /* first chunk; the others follow through chunk_next */
    uint32_t nblocks;
    uint32_t prev, next;  /* LRU list (head: most recent) or free list (next) */
    uint32_t epoch;       /* frame of the last use */
    uint32_t pins;
    uint32_t state;
    uint64_t exact;       /* bit b: block b holds decoded voxels */
    dctvol_mb_info mi;
} entry;

static entry *ents(const dctvol_mb_cache *c)
{
    return (entry *)c->entries;
}

static void lock(const dctvol_mb_cache *c)
{
    if (c->lock)
        c->lock(c->lock_ctx);
}

static void unlock(const dctvol_mb_cache *c)
{
    if (c->unlock)
        c->unlock(c->lock_ctx);
}

static size_t align_up(size_t n, size_t a)
{
    return (n + a - 1) / a * a;
}

/* Bytes the layout of nchunks chunks needs (after aligning the start to
 * 16), with its entries and hash table; the table sizes through the
 * pointers. */
static uint64_t layout_bytes(uint64_t nchunks, uint32_t *nent, uint32_t *hmask)
{
    uint64_t ne = nchunks / 4 + 1, h = 2, b;
    while (h < 2 * ne)
        h *= 2;
    b = nchunks * DCTVOL__CACHE_CHUNK;
    b += align_up((size_t)(nchunks * sizeof(uint32_t)), 16);
    b += ne * sizeof(entry);
    b += h * sizeof(uint32_t);
    *nent = (uint32_t)ne;
    *hmask = (uint32_t)(h - 1);
    return b + 16;
}

/* 8^3 blocks of the whole file: the product over the axes of the sum of
 * the macro-block sizes / 8. */
static uint64_t file_blocks(const dctvol_info *info)
{
    uint64_t total = 1;
    unsigned a;
    for (a = 0; a < 3; a++) {
        uint64_t s = 0;
        uint32_t i;
        if (info->dims[a] < 1 || info->dims[a] > DCTVOL_MAX_DIM ||
            info->mb_count[a] != dctvol_part_count(info->dims[a], dctvol_info_overlap(info)))
            return 0;
        for (i = 0; i < info->mb_count[a]; i++)
            s += dctvol_part_size(info->dims[a], i, dctvol_info_overlap(info)) / 8;
        total *= s;
    }
    return total;
}

uint64_t dctvol_cache_bytes(const dctvol_info *info)
{
    uint64_t blocks, bytes;
    uint32_t ne, hm;
    if (!info || (blocks = file_blocks(info)) == 0)
        return 0;
    /* enough chunks for every block and entries for every macro-block */
    while (blocks / 4 + 1 < info->mb_total)
        blocks++;
    bytes = layout_bytes(blocks, &ne, &hm);
    return bytes;
}

int dctvol_cache_init(dctvol_mb_cache *c, void *mem, size_t bytes)
{
    uint64_t n, lo, hi;
    uint32_t ne = 0, hm = 0, i;
    uint8_t *p;
    if (!c || (!mem && bytes > 0))
        return DCTVOL_E_ARG;
    memset(c, 0, sizeof *c);
    /* the largest chunk count whose layout fits (layout_bytes grows with n) */
    lo = 0;
    hi = bytes / DCTVOL__CACHE_CHUNK + 1;
    if (hi > 0xfffffff0u / 4)
        hi = 0xfffffff0u / 4;
    while (lo < hi) {
        uint64_t mid = (lo + hi + 1) / 2;
        if (layout_bytes(mid, &ne, &hm) <= bytes)
            lo = mid;
        else
            hi = mid - 1;
    }
    n = lo;
    c->magic = CACHE_MAGIC;
    c->st.bytes_total = bytes;
    c->free_chunk = c->free_entry = c->lru_head = c->lru_tail = NONE;
    if (n == 0 || mem == NULL)
        return 0;
    (void)layout_bytes(n, &ne, &hm);
    p = (uint8_t *)mem;
    p += (16 - (uintptr_t)p % 16) % 16;
    c->nchunks = (uint32_t)n;
    c->nentries = ne;
    c->hash_mask = hm;
    c->chunks = p;
    p += (size_t)n * DCTVOL__CACHE_CHUNK;
    c->chunk_next = (uint32_t *)(void *)p;
    p += align_up((size_t)n * sizeof(uint32_t), 16);
    c->entries = p;
    p += (size_t)ne * sizeof(entry);
    c->hash = (uint32_t *)(void *)p;
    for (i = 0; i < c->nchunks; i++)
        c->chunk_next[i] = i + 1 < c->nchunks ? i + 1 : NONE;
    c->free_chunk = 0;
    c->nfree = c->nchunks;
    for (i = 0; i < c->nentries; i++) {
        ents(c)[i].state = ENT_FREE;
        ents(c)[i].next = i + 1 < c->nentries ? i + 1 : NONE;
    }
    c->free_entry = 0;
    memset(c->hash, 0, ((size_t)c->hash_mask + 1) * sizeof(uint32_t));
    c->st.capacity_blocks = c->nchunks;
    return 0;
}

static int ok(const dctvol_mb_cache *c)
{
    return c && c->magic == CACHE_MAGIC;
}

static uint32_t home(const dctvol_mb_cache *c, uint32_t mb)
{
    return (uint32_t)((mb * 2654435761u) ^ (mb >> 15)) & c->hash_mask;
}

/* Slot of mb in the hash table, or NONE. */
static uint32_t find_slot(const dctvol_mb_cache *c, uint32_t mb)
{
    uint32_t i = home(c, mb);
    while (c->hash[i]) {
        if (ents(c)[c->hash[i] - 1].mb == mb)
            return i;
        i = (i + 1) & c->hash_mask;
    }
    return NONE;
}

static void hash_remove(dctvol_mb_cache *c, uint32_t i)
{
    uint32_t j = i;
    for (;;) {
        uint32_t k;
        j = (j + 1) & c->hash_mask;
        if (!c->hash[j])
            break;
        k = home(c, ents(c)[c->hash[j] - 1].mb);
        /* the element at j may move to the hole at i unless its home lies
         * cyclically in (i, j] */
        if (i <= j ? (k <= i || k > j) : (k <= i && k > j)) {
            c->hash[i] = c->hash[j];
            i = j;
        }
    }
    c->hash[i] = 0;
}

static void lru_unlink(dctvol_mb_cache *c, uint32_t e)
{
    entry *x = &ents(c)[e];
    if (x->prev != NONE)
        ents(c)[x->prev].next = x->next;
    else
        c->lru_head = x->next;
    if (x->next != NONE)
        ents(c)[x->next].prev = x->prev;
    else
        c->lru_tail = x->prev;
    x->prev = x->next = NONE;
}

static void lru_front(dctvol_mb_cache *c, uint32_t e)
{
    entry *x = &ents(c)[e];
    x->prev = NONE;
    x->next = c->lru_head;
    if (c->lru_head != NONE)
        ents(c)[c->lru_head].prev = e;
    c->lru_head = e;
    if (c->lru_tail == NONE)
        c->lru_tail = e;
}

/* Remove entry e (not pinned) and free its chunks. */
static void drop(dctvol_mb_cache *c, uint32_t e)
{
    entry *x = &ents(c)[e];
    uint32_t slot = find_slot(c, x->mb), k, last = x->first;
    if (slot != NONE)
        hash_remove(c, slot);
    lru_unlink(c, e);
    if (x->nblocks > 0) {
        for (k = 1; k < x->nblocks; k++)
            last = c->chunk_next[last];
        c->chunk_next[last] = c->free_chunk;
        c->free_chunk = x->first;
        c->nfree += x->nblocks;
    }
    c->st.bytes_used -= (uint64_t)x->nblocks * DCTVOL__CACHE_CHUNK;
    c->st.entries--;
    x->state = ENT_FREE;
    x->next = c->free_entry;
    c->free_entry = e;
}

static void clear_all(dctvol_mb_cache *c)
{
    while (c->lru_tail != NONE)
        drop(c, c->lru_tail);
}

int dctvol_cache_clear(dctvol_mb_cache *c)
{
    uint32_t e;
    int err = 0;
    if (!ok(c))
        return DCTVOL_E_ARG;
    lock(c);
    for (e = c->lru_head; e != NONE; e = ents(c)[e].next)
        if (ents(c)[e].pins)
            err = DCTVOL_E_STATE; /* in use by a renderer: keep everything */
    if (!err) {
        clear_all(c);
        c->bound = 0;
    }
    unlock(c);
    return err;
}

int dctvol_cache_frame(dctvol_mb_cache *c)
{
    if (!ok(c))
        return DCTVOL_E_ARG;
    lock(c);
    c->epoch++;
    unlock(c);
    return 0;
}

int dctvol_cache_get_stats(const dctvol_mb_cache *c, dctvol_cache_stats *out)
{
    if (!ok(c) || !out)
        return DCTVOL_E_ARG;
    lock(c);
    *out = c->st;
    unlock(c);
    return 0;
}

int dctvol_cache_set_lock(dctvol_mb_cache *c, void (*lk)(void *ctx), void (*ul)(void *ctx), void *ctx)
{
    if (!ok(c) || (!lk) != (!ul))
        return DCTVOL_E_ARG;
    c->lock = lk;
    c->unlock = ul;
    c->lock_ctx = ctx;
    return 0;
}

/* ---- for the renderer (render_internal.h) ------------------------------------------- */

int dctvol__cache_bind(dctvol_mb_cache *c, const dctvol_info *in, unsigned idct)
{
    int same;
    if (!ok(c))
        return DCTVOL_E_ARG;
    lock(c);
    same = c->bound && c->id_dims[0] == in->dims[0] && c->id_dims[1] == in->dims[1] &&
           c->id_dims[2] == in->dims[2] && c->id_type == in->type && c->id_bits == in->bits &&
           c->id_idct == idct && c->id_mbs == in->mb_total && c->id_size == in->file_size &&
           c->id_index == in->index_offset;
    if (!same) {
        uint32_t e;
        for (e = c->lru_head; e != NONE; e = ents(c)[e].next)
            if (ents(c)[e].pins) {
                unlock(c);
                return DCTVOL_E_STATE; /* another file's entry is being copied */
            }
        clear_all(c);
        memcpy(c->id_dims, in->dims, sizeof c->id_dims);
        c->id_type = in->type;
        c->id_bits = in->bits;
        c->id_idct = idct;
        c->id_mbs = in->mb_total;
        c->id_size = in->file_size;
        c->id_index = in->index_offset;
        c->bound = 1;
    }
    unlock(c);
    return 0;
}

uint32_t dctvol__cache_find(dctvol_mb_cache *c, uint32_t mb, dctvol_mb_info *mi, uint64_t *exact)
{
    uint32_t slot, e = NONE;
    lock(c);
    slot = c->nentries ? find_slot(c, mb) : NONE;
    if (slot != NONE && ents(c)[c->hash[slot] - 1].state == ENT_READY) {
        entry *x;
        e = c->hash[slot] - 1;
        x = &ents(c)[e];
        x->pins++;
        x->epoch = c->epoch;
        lru_unlink(c, e);
        lru_front(c, e);
        *mi = x->mi;
        *exact = x->exact;
    }
    unlock(c);
    return e;
}

uint32_t dctvol__cache_chunks(const dctvol_mb_cache *c, uint32_t h, uint8_t *chunk[DCTVOL_MB_BLOCKS])
{
    const entry *x = &ents(c)[h];
    uint32_t k, ch = x->first;
    for (k = 0; k < x->nblocks; k++) {
        chunk[k] = c->chunks + (size_t)ch * DCTVOL__CACHE_CHUNK;
        ch = c->chunk_next[ch];
    }
    return x->nblocks;
}

void dctvol__cache_release(dctvol_mb_cache *c, uint32_t h, int hit)
{
    lock(c);
    if (h != NONE && ents(c)[h].pins)
        ents(c)[h].pins--;
    if (hit)
        c->st.hits++;
    else
        c->st.misses++;
    unlock(c);
}

uint32_t dctvol__cache_reserve(dctvol_mb_cache *c, uint32_t mb, uint32_t nblocks)
{
    uint32_t slot, e = NONE, v;
    lock(c);
    if (nblocks > DCTVOL_MB_BLOCKS || nblocks > c->nchunks || c->nentries == 0)
        goto out;
    slot = find_slot(c, mb);
    if (slot != NONE) {
        uint32_t old = c->hash[slot] - 1;
        if (ents(c)[old].pins || ents(c)[old].state != ENT_READY)
            goto out; /* someone copies it, or fills it */
        drop(c, old);
        c->st.evictions++;
    }
    /* room: the least recently used entries not pinned and not of this frame */
    v = c->lru_tail;
    while ((c->nfree < nblocks || c->free_entry == NONE) && v != NONE) {
        uint32_t prev = ents(c)[v].prev;
        if (!ents(c)[v].pins && ents(c)[v].state == ENT_READY && ents(c)[v].epoch != c->epoch) {
            drop(c, v);
            c->st.evictions++;
        }
        v = prev;
    }
    if (c->nfree < nblocks || c->free_entry == NONE)
        goto out;
    {
        entry *x;
        uint32_t k, ch;
        e = c->free_entry;
        x = &ents(c)[e];
        c->free_entry = x->next;
        x->mb = mb;
        x->nblocks = nblocks;
        x->first = NONE;
        if (nblocks > 0) {
            x->first = c->free_chunk;
            for (k = 0, ch = x->first; k + 1 < nblocks; k++)
                ch = c->chunk_next[ch];
            c->free_chunk = c->chunk_next[ch];
            c->nfree -= nblocks;
        }
        x->state = ENT_FILLING;
        x->pins = 1;
        x->epoch = c->epoch;
        x->exact = 0;
        x->prev = x->next = NONE;
        lru_front(c, e);
        for (slot = home(c, mb); c->hash[slot]; slot = (slot + 1) & c->hash_mask)
            ;
        c->hash[slot] = e + 1;
        c->st.bytes_used += (uint64_t)nblocks * DCTVOL__CACHE_CHUNK;
        c->st.entries++;
    }
out:
    unlock(c);
    return e;
}

void dctvol__cache_publish(dctvol_mb_cache *c, uint32_t h, const dctvol_mb_info *mi, uint64_t exact)
{
    lock(c);
    ents(c)[h].mi = *mi;
    ents(c)[h].exact = exact;
    ents(c)[h].state = ENT_READY;
    ents(c)[h].pins--;
    c->st.inserts++;
    unlock(c);
}
