/*
 * test_crc32.c - dctvol_crc32 against its check value, chaining, and zlib's
 * crc32() on random buffers of many lengths and alignments.
 *
 * Links with -lz (zlib1g-dev) for the reference.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>
#include <zlib.h>

#include "dctvol.h"

static uint64_t rng_state = 0x0123456789ABCDEFu;

static uint64_t rnd(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 0x2545F4914F6CDD1Du;
}

/* Bit-at-a-time definition, independent of the tables. */
static uint32_t crc_bitwise(uint32_t crc, const uint8_t *p, size_t n)
{
    crc = ~crc;
    while (n--) {
        unsigned k;
        crc ^= *p++;
        for (k = 0; k < 8; k++)
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

static uint8_t big[1 << 20];

static void test_check_value(void **state)
{
    (void)state;
    assert_int_equal(dctvol_crc32(0, "123456789", 9), 0xCBF43926u);
    assert_int_equal(dctvol_crc32(0, "", 0), 0);
    assert_int_equal(dctvol_crc32(0x12345678u, "", 0), 0x12345678u);
    assert_int_equal(dctvol_crc32(0x12345678u, NULL, 0), 0x12345678u);
    assert_int_equal(dctvol_crc32(0, "a", 1), 0xE8B7BE43u);
    assert_int_equal(dctvol_crc32(0, "The quick brown fox jumps over the lazy dog", 43), 0x414FA339u);
}

static void test_chaining(void **state)
{
    uint8_t buf[300];
    size_t i, cut;
    uint32_t whole;
    (void)state;

    for (i = 0; i < sizeof buf; i++)
        buf[i] = (uint8_t)rnd();
    whole = dctvol_crc32(0, buf, sizeof buf);
    assert_int_equal(whole, crc_bitwise(0, buf, sizeof buf));
    for (cut = 0; cut <= sizeof buf; cut++) {
        uint32_t c = dctvol_crc32(0, buf, cut);
        assert_int_equal(dctvol_crc32(c, buf + cut, sizeof buf - cut), whole);
    }
    /* three pieces, every byte on its own */
    {
        uint32_t c = 0;
        for (i = 0; i < sizeof buf; i++)
            c = dctvol_crc32(c, buf + i, 1);
        assert_int_equal(c, whole);
    }
}

static void test_zlib(void **state)
{
    size_t len, off, i;
    (void)state;

    for (i = 0; i < sizeof big; i++)
        big[i] = (uint8_t)rnd();
    for (len = 0; len <= 1100; len++) {
        for (off = 0; off < 8; off++) {
            uint32_t seed = (len & 3) == 0 ? 0 : (uint32_t)rnd();
            uLong z = crc32((uLong)seed, big + off + 7 * len, (uInt)len);
            assert_int_equal(dctvol_crc32(seed, big + off + 7 * len, len), (uint32_t)z);
        }
    }
    for (i = 0; i < 40; i++) {
        size_t n = (size_t)(rnd() % (sizeof big - 64));
        off = (size_t)(rnd() % 64);
        assert_int_equal(dctvol_crc32(0, big + off, n), (uint32_t)crc32(0, big + off, (uInt)n));
    }
    assert_int_equal(dctvol_crc32(0, big, sizeof big), (uint32_t)crc32(0, big, (uInt)sizeof big));
    assert_int_equal(dctvol_crc32(0, big, 4099), crc_bitwise(0, big, 4099));

    /* constant buffers */
    memset(big, 0xFF, 4096);
    assert_int_equal(dctvol_crc32(0, big, 4096), (uint32_t)crc32(0, big, 4096));
    memset(big, 0, 4096);
    assert_int_equal(dctvol_crc32(0, big, 4096), (uint32_t)crc32(0, big, 4096));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_check_value),
        cmocka_unit_test(test_chaining),
        cmocka_unit_test(test_zlib),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
