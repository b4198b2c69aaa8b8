/*
 * jpegls_peer.c - JPEG-LS (ITU-T T.87, CharLS from Debian's libcharls-dev)
 * as a lossless and near-lossless peer of dctvol's residual layer (issue
 * 15): the volume coded slice by slice (JPEG-LS is 2D; every slice is its
 * own image, so it keeps random access per slice), each slice decoded again
 * to measure what came back.
 *
 *   jpegls_peer RAW X Y Z u8|u16 BITS NEAR
 *
 * prints one line: bytes, bits per voxel, SNR (eq. 19, as dctvol-compare-raw),
 * max error. NEAR = 0 is lossless (the decoded slices are checked equal).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <charls/charls.h>

static void die(const char *what)
{
    fprintf(stderr, "jpegls_peer: %s\n", what);
    exit(1);
}

int main(int argc, char **argv)
{
    unsigned long X, Y, Z, z, bits, near, i;
    size_t bpv, plane, total = 0;
    unsigned char *vol, *enc, *dec;
    double sx = 0, se = 0;
    long maxe = 0;
    FILE *f;
    if (argc != 8)
        die("usage: jpegls_peer RAW X Y Z u8|u16 BITS NEAR");
    X = strtoul(argv[2], NULL, 10), Y = strtoul(argv[3], NULL, 10), Z = strtoul(argv[4], NULL, 10);
    bpv = strcmp(argv[5], "u8") == 0 ? 1 : 2;
    bits = strtoul(argv[6], NULL, 10);
    near = strtoul(argv[7], NULL, 10);
    plane = (size_t)X * Y * bpv;
    vol = malloc(plane * Z);
    enc = malloc(2 * plane + 4096);
    dec = malloc(plane);
    if (!vol || !enc || !dec)
        die("out of memory");
    if (!(f = fopen(argv[1], "rb")) || fread(vol, plane, Z, f) != Z)
        die("cannot read the volume");
    fclose(f);
    for (z = 0; z < Z; z++) {
        charls_jpegls_encoder *e = charls_jpegls_encoder_create();
        charls_jpegls_decoder *d = charls_jpegls_decoder_create();
        charls_frame_info fi;
        size_t n = 0;
        const unsigned char *src = vol + plane * z;
        fi.width = (uint32_t)X;
        fi.height = (uint32_t)Y;
        fi.bits_per_sample = (int32_t)bits;
        fi.component_count = 1;
        if (!e || !d || charls_jpegls_encoder_set_frame_info(e, &fi) ||
            charls_jpegls_encoder_set_near_lossless(e, (int32_t)near) ||
            charls_jpegls_encoder_set_destination_buffer(e, enc, 2 * plane + 4096) ||
            charls_jpegls_encoder_encode_from_buffer(e, src, plane, 0) || charls_jpegls_encoder_get_bytes_written(e, &n))
            die("encoding failed");
        if (charls_jpegls_decoder_set_source_buffer(d, enc, n) || charls_jpegls_decoder_read_header(d) ||
            charls_jpegls_decoder_decode_to_buffer(d, dec, plane, 0))
            die("decoding failed");
        total += n;
        for (i = 0; i < (unsigned long)(X * Y); i++) {
            long a = bpv == 1 ? src[i] : (long)(src[2 * i] | src[2 * i + 1] << 8);
            long b = bpv == 1 ? dec[i] : (long)(dec[2 * i] | dec[2 * i + 1] << 8);
            sx += (double)a * a;
            se += (double)(a - b) * (a - b);
            if (labs(a - b) > maxe)
                maxe = labs(a - b);
        }
        charls_jpegls_encoder_destroy(e);
        charls_jpegls_decoder_destroy(d);
    }
    if (near == 0 && maxe != 0)
        die("lossless mode did not give the slices back");
    printf("bytes %lu bpv %.4f snr_db %.3f max_abs_diff %ld\n", (unsigned long)total,
           8.0 * (double)total / ((double)X * Y * Z), se > 0 ? 10 * log10(sx / se) : INFINITY, maxe);
    free(vol);
    free(enc);
    free(dec);
    return 0;
}
