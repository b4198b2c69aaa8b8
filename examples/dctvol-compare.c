/*
 * dctvol-compare - compare two PNG pictures (e.g. a rendering from the
 * compressed file against one from the original volume): differences and
 * the PSNR over the R, G and B samples.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tool.h"

#define MAX_EDGE 65535u

static void usage(void)
{
    printf("usage: dctvol-compare A.png B.png [--min-psnr dB]\n"
           "\n"
           "Reads two PNG files of the same size (8- or 16-bit grey, grey+alpha, palette,\n"
           "RGB or RGBA; all converted to 8-bit RGBA) and prints, one \"key: value\" a line:\n"
           "  size                 WxH\n"
           "  pixels_differing     pixels whose R, G or B differ\n"
           "  max_abs_diff         largest |a - b| of an R, G or B sample\n"
           "  mean_abs_diff        mean |a - b| over the R, G and B samples\n"
           "  alpha_max_abs_diff   largest |a - b| of alpha (255 where a file has none)\n"
           "  rmse                 root mean square difference over R, G, B\n"
           "  psnr_db              10 log10(255^2 / mse), \"inf\" when R, G, B are identical\n"
           "psnr_db is always the last line.\n"
           "\n"
           "  --min-psnr dB   exit 1 (after printing) when the PSNR is below dB\n");
}

static int load(const char *path, uint8_t **pix, uint32_t *w, uint32_t *h)
{
    char msg[200];
    int has_alpha;
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        tool_error(path, "cannot open");
        return -1;
    }
    if (tool_png_read_rgba8(f, MAX_EDGE, pix, w, h, &has_alpha, msg, sizeof msg) != 0) {
        tool_error(path, "%s", msg);
        fclose(f);
        return -1;
    }
    fclose(f);
    return 0;
}

int main(int argc, char **argv)
{
    const char *pa, *pb, *v;
    uint8_t *a = NULL, *b = NULL;
    uint32_t wa = 0, ha = 0, wb = 0, hb = 0;
    double min_psnr = 0, sq = 0, sum = 0, mse, psnr, n;
    int have_min = 0, i, maxd = 0, maxa = 0;
    unsigned long long differing = 0;
    size_t p, npix;

    tool_set_name(argv[0]);
    if (tool_wants_help(argc, argv)) {
        usage();
        return 0;
    }
    if (argc < 3 || argv[1][0] == '-' || argv[2][0] == '-')
        tool_usage_error(NULL, "needs two PNG files");
    pa = argv[1];
    pb = argv[2];
    for (i = 3; i < argc; i++) {
        if (tool_opt(argc, argv, &i, "--min-psnr", &v)) {
            if (tool_parse_double(v, -1000, 1000, &min_psnr) != 0)
                tool_usage_error("--min-psnr", "expected a number of dB, not \"%s\"", v);
            have_min = 1;
        } else {
            tool_usage_error(argv[i], "unknown option");
        }
    }
    if (load(pa, &a, &wa, &ha) != 0)
        return TOOL_EXIT_FAIL;
    if (load(pb, &b, &wb, &hb) != 0) {
        free(a);
        return TOOL_EXIT_FAIL;
    }
    if (wa != wb || ha != hb) {
        tool_error(pb, "is %lux%lu, but %s is %lux%lu", (unsigned long)wb, (unsigned long)hb, pa,
                   (unsigned long)wa, (unsigned long)ha);
        free(a);
        free(b);
        return TOOL_EXIT_FAIL;
    }
    npix = (size_t)wa * ha;
    for (p = 0; p < npix; p++) {
        const uint8_t *x = a + 4 * p, *y = b + 4 * p;
        int c, any = 0, da = abs((int)x[3] - (int)y[3]);
        for (c = 0; c < 3; c++) {
            int d = abs((int)x[c] - (int)y[c]);
            any |= d;
            sum += d;
            sq += (double)d * d;
            if (d > maxd)
                maxd = d;
        }
        if (da > maxa)
            maxa = da;
        differing += any != 0;
    }
    free(a);
    free(b);
    n = 3.0 * (double)npix;
    mse = sq / n;
    printf("size: %lux%lu\n", (unsigned long)wa, (unsigned long)ha);
    printf("pixels_differing: %llu\n", differing);
    printf("max_abs_diff: %d\n", maxd);
    printf("mean_abs_diff: %.6f\n", sum / n);
    printf("alpha_max_abs_diff: %d\n", maxa);
    printf("rmse: %.6f\n", sqrt(mse));
    psnr = sq == 0 ? HUGE_VAL : 10.0 * log10(255.0 * 255.0 / mse);
    if (sq == 0)
        printf("psnr_db: inf\n");
    else
        printf("psnr_db: %.2f\n", psnr);
    if (fflush(stdout) != 0 || ferror(stdout)) {
        tool_error(NULL, "cannot write the results");
        return TOOL_EXIT_FAIL;
    }
    if (have_min && psnr < min_psnr) {
        tool_error(pb, "PSNR %.2f dB is below --min-psnr %g", psnr, min_psnr);
        return TOOL_EXIT_FAIL;
    }
    return 0;
}
