/*
 * tool_tf.c - transfer-function text files for dctvol-render, and its
 * built-in presets (written in the same format, so that --print-preset
 * gives a file to start from).
 *
 * The format is documented at tool_tf_parse_range in tool.h. The parser
 * takes untrusted text: it works on (pointer, length) without relying on a
 * terminating NUL, never copies more than a bounded token, rejects control
 * characters and non-ASCII bytes outside comments, accepts only plain
 * decimal numbers (no hex, inf or nan, which strtod would take) within
 * stated bounds, and checks everything dctvol_render_init checks, so that a
 * text it accepts never makes the renderer fail with DCTVOL_E_TF. Every
 * error names its line.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dctvol_render.h"
#include "tool.h"

#define MAX_FIELDS 6     /* keyword and up to 5 arguments (4 used) */
#define MAX_NUMBER 64    /* longest number token */
#define QUOTE_MAX 24     /* longest token quoted in a message */
#define VALUE_LIMIT 1e7  /* |voxel value| in value units */
#define FRAC_LIMIT 100.0 /* |fraction| in fraction units */
#define GRAD_LIMIT DCTVOL_TF_BIG /* FULL in value units per world unit */
#define LIGHT_LIMIT 1e6  /* |light component| */

/* Keywords that may be given once. */
enum { K_MODE, K_UNITS, K_GRADIENT, K_SHADING, K_AMBIENT, K_DIFFUSE, K_SPECULAR, K_SHININESS,
       K_MIPWIN, K_TWOSIDED, K_SINGLE };

typedef struct field {
    const char *p;
    size_t n;
} field;

typedef struct parser {
    dctvol_transfer tf;
    double vmin, vmax;
    int fraction;
    int phys;                      /* positions in the volume's physical unit (units HU, physical) */
    const dctvol_geometry *geom;   /* the volume's rescale and unit, or NULL */
    unsigned long line;
    unsigned long once[K_SINGLE];  /* line where each was given, 0 = not yet */
    unsigned long first_value;     /* line of the first value position, 0 = none */
    unsigned long alpha_line[DCTVOL_TF_MAX], color_line[DCTVOL_TF_MAX];
    char *err;
    size_t errlen;
} parser;

static void fail_msg(parser *ps, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* fail(ps, fmt, ...): the message for the current line, and -1. A macro so
 * that the -1 is visible where it is returned: the static analyzer does not
 * follow variadic calls and would otherwise take any result as possible. */
#define fail(...) (fail_msg(__VA_ARGS__), -1)

static void fail_msg(parser *ps, const char *fmt, ...)
{
    va_list ap;
    int n;

    if (ps->err == NULL || ps->errlen == 0)
        return;
    n = snprintf(ps->err, ps->errlen, "line %lu: ", ps->line);
    if (n >= 0 && (size_t)n < ps->errlen) {
        va_start(ap, fmt);
        vsnprintf(ps->err + n, ps->errlen - (size_t)n, fmt, ap);
        va_end(ap);
    }
}

/* A field as a printable, bounded C string (fields hold printable ASCII). */
static const char *quote(const field *f, char buf[QUOTE_MAX + 4])
{
    size_t n = f->n > QUOTE_MAX ? QUOTE_MAX : f->n;
    memcpy(buf, f->p, n);
    /* cppcheck-suppress knownConditionTrueFalse ; true when f->n > QUOTE_MAX (cppcheck misreads the ?:) */
    if (n < f->n) {
        memcpy(buf + n, "...", 3);
        n += 3;
    }
    buf[n] = '\0';
    return buf;
}

static int is(const field *f, const char *word)
{
    size_t n = strlen(word);
    return f->n == n && memcmp(f->p, word, n) == 0;
}

/* Plain decimal: [+-] digits [. digits] [e [+-] digits], a digit somewhere
 * before the exponent. */
static int decimal_syntax(const char *s, size_t n)
{
    size_t i = 0, digits = 0;

    if (i < n && (s[i] == '+' || s[i] == '-'))
        i++;
    while (i < n && s[i] >= '0' && s[i] <= '9')
        i++, digits++;
    if (i < n && s[i] == '.') {
        i++;
        while (i < n && s[i] >= '0' && s[i] <= '9')
            i++, digits++;
    }
    if (digits == 0)
        return -1;
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        size_t ed = 0;
        i++;
        if (i < n && (s[i] == '+' || s[i] == '-'))
            i++;
        while (i < n && s[i] >= '0' && s[i] <= '9')
            i++, ed++;
        if (ed == 0)
            return -1;
    }
    return i == n ? 0 : -1;
}

/* Field f as a number in [lo, hi]; what names it in the message. */
static int number(parser *ps, const field *f, const char *what, double lo, double hi, double *out)
{
    char buf[MAX_NUMBER + 1], q[QUOTE_MAX + 4];
    double v;

    if (f->n > MAX_NUMBER || decimal_syntax(f->p, f->n) != 0)
        return fail(ps, "%s: expected a number, not \"%s\"", what, quote(f, q));
    memcpy(buf, f->p, f->n);
    buf[f->n] = '\0';
    v = strtod(buf, NULL);
    if (!isfinite(v) || v < lo || v > hi)
        return fail(ps, "%s: %s is outside %g..%g", what, quote(f, q), lo, hi);
    *out = v;
    return 0;
}

/* A value position: a voxel value, or a fraction of [vmin, vmax]. */
static int position(parser *ps, const field *f, const char *what, float *out)
{
    double x, v;

    if (ps->fraction) {
        if (number(ps, f, what, -FRAC_LIMIT, FRAC_LIMIT, &x) != 0)
            return -1;
        v = ps->vmin + x * (ps->vmax - ps->vmin);
    } else if (ps->phys) {
        /* a physical value p is the stored value (p - intercept) / slope */
        if (number(ps, f, what, -VALUE_LIMIT, VALUE_LIMIT, &x) != 0)
            return -1;
        v = (x - ps->geom->intercept) / ps->geom->slope;
        if (!(fabs(v) <= VALUE_LIMIT))
            return fail(ps, "%s: %g is outside the stored values' range after the rescale", what, x);
    } else {
        if (number(ps, f, what, -VALUE_LIMIT, VALUE_LIMIT, &v) != 0)
            return -1;
    }
    if (ps->first_value == 0)
        ps->first_value = ps->line;
    *out = (float)v;
    return 0;
}

static int on_off(parser *ps, const field *f, const char *what, int *out)
{
    char q[QUOTE_MAX + 4];
    if (is(f, "on"))
        *out = 1;
    else if (is(f, "off"))
        *out = 0;
    else
        return fail(ps, "%s: expected on or off, not \"%s\"", what, quote(f, q));
    return 0;
}

static int nargs(parser *ps, const char *kw, size_t got, size_t lo, size_t hi, const char *form)
{
    if (got < lo || got > hi)
        return fail(ps, "%s takes %s (%lu field%s given)", kw, form, (unsigned long)got,
                    got == 1 ? "" : "s");
    return 0;
}

static int once(parser *ps, unsigned k, const char *kw)
{
    if (ps->once[k] != 0)
        return fail(ps, "%s given twice (first on line %lu)", kw, ps->once[k]);
    ps->once[k] = ps->line;
    return 0;
}

static int light_line(parser *ps, const field *a)
{
    double c[3];
    unsigned k;

    if (ps->tf.nlights >= DCTVOL_MAX_LIGHTS)
        return fail(ps, "more than %d light lines", DCTVOL_MAX_LIGHTS);
    for (k = 0; k < 3; k++)
        if (number(ps, &a[k], "light", -LIGHT_LIMIT, LIGHT_LIMIT, &c[k]) != 0)
            return -1;
    if (c[0] * c[0] + c[1] * c[1] + c[2] * c[2] < 1e-12)
        return fail(ps, "light: the direction must not be zero");
    for (k = 0; k < 3; k++)
        ps->tf.light[ps->tf.nlights][k] = (float)c[k];
    ps->tf.nlights++;
    return 0;
}

static int alpha_line(parser *ps, const field *a)
{
    dctvol_transfer *tf = &ps->tf;
    double op;
    float v;

    if (tf->nalpha >= DCTVOL_TF_MAX)
        return fail(ps, "more than %d alpha points", DCTVOL_TF_MAX);
    if (position(ps, &a[0], "alpha", &v) != 0 ||
        number(ps, &a[1], "alpha opacity", 0, 1, &op) != 0)
        return -1;
    if (tf->nalpha > 0 && !(v > tf->alpha[tf->nalpha - 1].value))
        return fail(ps, "alpha point at %.9g does not follow the one at %.9g (line %lu): values must "
                        "increase",
                    (double)v, (double)tf->alpha[tf->nalpha - 1].value,
                    ps->alpha_line[tf->nalpha - 1]);
    tf->alpha[tf->nalpha].value = v;
    tf->alpha[tf->nalpha].alpha = (float)op;
    ps->alpha_line[tf->nalpha++] = ps->line;
    return 0;
}

static int color_line(parser *ps, const field *a)
{
    dctvol_transfer *tf = &ps->tf;
    double c[3];
    unsigned k;
    float v;

    if (tf->ncolor >= DCTVOL_TF_MAX)
        return fail(ps, "more than %d color points", DCTVOL_TF_MAX);
    if (position(ps, &a[0], "color", &v) != 0)
        return -1;
    for (k = 0; k < 3; k++)
        if (number(ps, &a[1 + k], "color component", 0, 1, &c[k]) != 0)
            return -1;
    if (tf->ncolor > 0 && !(v > tf->color[tf->ncolor - 1].value))
        return fail(ps, "color point at %.9g does not follow the one at %.9g (line %lu): values must "
                        "increase",
                    (double)v, (double)tf->color[tf->ncolor - 1].value,
                    ps->color_line[tf->ncolor - 1]);
    tf->color[tf->ncolor].value = v;
    for (k = 0; k < 3; k++)
        tf->color[tf->ncolor].rgb[k] = (float)c[k];
    ps->color_line[tf->ncolor++] = ps->line;
    return 0;
}

static int gradient_line(parser *ps, const field *a, size_t n)
{
    double g = 0;

    if (on_off(ps, &a[0], "gradient", &ps->tf.gradient_weight) != 0)
        return -1;
    if (n == 2) {
        if (!ps->tf.gradient_weight)
            return fail(ps, "gradient off takes no FULL value");
        if (ps->fraction) {
            if (number(ps, &a[1], "gradient FULL", 0, FRAC_LIMIT, &g) != 0)
                return -1;
            g *= ps->vmax - ps->vmin;
        } else if (ps->phys) {
            if (number(ps, &a[1], "gradient FULL", 0, GRAD_LIMIT, &g) != 0)
                return -1;
            g /= ps->geom->slope;
        } else if (number(ps, &a[1], "gradient FULL", 0, GRAD_LIMIT, &g) != 0) {
            return -1;
        }
        if (ps->first_value == 0)
            ps->first_value = ps->line;
        if (g != 0 && !(g >= DCTVOL_TF_EPS && g <= DCTVOL_TF_BIG))
            return fail(ps, "gradient FULL must be 0 or %g..%g value units", DCTVOL_TF_EPS, DCTVOL_TF_BIG);
    }
    ps->tf.gradient_full = (float)g;
    return 0;
}

/* One line's fields: f[0] the keyword, n - 1 arguments. */
static int line_fields(parser *ps, const field *f, size_t n)
{
    static const char *const scalar_kw[] = {"ambient", "diffuse", "specular", "shininess"};
    const field *a = f + 1;
    size_t na = n - 1;
    char q[QUOTE_MAX + 4];
    unsigned k;

    if (is(f, "mode")) {
        if (once(ps, K_MODE, "mode") != 0 || nargs(ps, "mode", na, 1, 1, "composite or mip") != 0)
            return -1;
        if (is(a, "composite"))
            ps->tf.mode = DCTVOL_MODE_COMPOSITE;
        else if (is(a, "mip"))
            ps->tf.mode = DCTVOL_MODE_MIP;
        else
            return fail(ps, "mode: expected composite or mip, not \"%s\"", quote(a, q));
        return 0;
    }
    if (is(f, "units")) {
        if (once(ps, K_UNITS, "units") != 0 ||
            nargs(ps, "units", na, 1, 1, "value, fraction, HU or physical") != 0)
            return -1;
        if (ps->first_value != 0)
            return fail(ps, "units must come before the first value (line %lu)", ps->first_value);
        if (is(a, "value")) {
            ps->fraction = 0;
        } else if (is(a, "fraction")) {
            ps->fraction = 1;
        } else if (is(a, "HU") || is(a, "physical")) {
            if (ps->geom == NULL)
                return fail(ps, "units %s needs a volume with a rescale (a geometry block: dctvol-compress "
                                "--rescale m,b --unit HU, or a NIfTI input)",
                            quote(a, q));
            if (is(a, "HU") && strcmp(ps->geom->unit, "HU") != 0)
                return fail(ps, "units HU: the volume's values are in \"%s\", not HU (dctvol-compress --unit HU)",
                            ps->geom->unit);
            if (!(ps->geom->slope > 0))
                return fail(ps, "units %s: the volume's rescale slope %g is not positive", quote(a, q),
                            ps->geom->slope);
            ps->fraction = 0;
            ps->phys = 1;
        } else {
            return fail(ps, "units: expected value, fraction, HU or physical, not \"%s\"", quote(a, q));
        }
        return 0;
    }
    if (is(f, "alpha"))
        return nargs(ps, "alpha", na, 2, 2, "VALUE A") != 0 ? -1 : alpha_line(ps, a);
    if (is(f, "color") || is(f, "colour"))
        return nargs(ps, "color", na, 4, 4, "VALUE R G B") != 0 ? -1 : color_line(ps, a);
    if (is(f, "light"))
        return nargs(ps, "light", na, 3, 3, "X Y Z") != 0 ? -1 : light_line(ps, a);
    if (is(f, "gradient")) {
        if (once(ps, K_GRADIENT, "gradient") != 0 ||
            nargs(ps, "gradient", na, 1, 2, "on [FULL] or off") != 0)
            return -1;
        return gradient_line(ps, a, na);
    }
    if (is(f, "shading")) {
        if (once(ps, K_SHADING, "shading") != 0 || nargs(ps, "shading", na, 1, 1, "on or off") != 0)
            return -1;
        return on_off(ps, a, "shading", &ps->tf.shading);
    }
    if (is(f, "two-sided")) {
        if (once(ps, K_TWOSIDED, "two-sided") != 0 || nargs(ps, "two-sided", na, 1, 1, "on or off") != 0)
            return -1;
        return on_off(ps, a, "two-sided", &ps->tf.two_sided);
    }
    if (is(f, "mip-window")) {
        float lo, hi;
        if (once(ps, K_MIPWIN, "mip-window") != 0 ||
            nargs(ps, "mip-window", na, 2, 2, "LO HI") != 0 ||
            position(ps, &a[0], "mip-window", &lo) != 0 ||
            position(ps, &a[1], "mip-window", &hi) != 0)
            return -1;
        if (!((double)hi - lo >= DCTVOL_TF_EPS))
            return fail(ps, "mip-window: LO must be below HI by %g at least", DCTVOL_TF_EPS);
        ps->tf.mip_window[0] = lo;
        ps->tf.mip_window[1] = hi;
        return 0;
    }
    for (k = 0; k < 4; k++) {
        if (is(f, scalar_kw[k])) {
            double x;
            if (once(ps, K_AMBIENT + k, scalar_kw[k]) != 0 ||
                nargs(ps, scalar_kw[k], na, 1, 1, "a number") != 0 ||
                number(ps, a, scalar_kw[k], 0, k == 3 ? 1000 : 16, &x) != 0)
                return -1;
            if (k == 0)
                ps->tf.ambient = (float)x;
            else if (k == 1)
                ps->tf.diffuse = (float)x;
            else if (k == 2)
                ps->tf.specular = (float)x;
            else
                ps->tf.shininess = (float)x;
            return 0;
        }
    }
    return fail(ps, "unknown keyword \"%s\" (expected mode, units, alpha, color, gradient, "
                    "shading, two-sided, ambient, diffuse, specular, shininess, light or mip-window)",
                quote(f, q));
}

/* Split line [p, p + n) into fields and handle them. */
static int one_line(parser *ps, const char *p, size_t n)
{
    field f[MAX_FIELDS];
    size_t nf = 0, i = 0;

    if (n > 0 && p[n - 1] == '\r')
        n--;
    while (i < n) {
        unsigned char c = (unsigned char)p[i];
        if (c == '#')
            break;
        if (c == ' ' || c == '\t') {
            i++;
            continue;
        }
        if (c < 0x20 || c >= 0x7f)
            return fail(ps, "unexpected byte 0x%02x (column %lu)", c, (unsigned long)i + 1);
        if (nf == MAX_FIELDS)
            return fail(ps, "too many fields");
        f[nf].p = p + i;
        while (i < n && p[i] != ' ' && p[i] != '\t' && p[i] != '#' &&
               (unsigned char)p[i] >= 0x20 && (unsigned char)p[i] < 0x7f)
            i++;
        f[nf].n = (size_t)(p + i - f[nf].p);
        nf++;
    }
    return nf == 0 ? 0 : line_fields(ps, f, nf);
}

int tool_tf_parse_range(const char *text, size_t len, double vmin, double vmax,
                        dctvol_transfer *tf, char *err, size_t errlen)
{
    return tool_tf_parse_geom(text, len, vmin, vmax, NULL, tf, err, errlen);
}

int tool_tf_parse_geom(const char *text, size_t len, double vmin, double vmax, const dctvol_geometry *g,
                       dctvol_transfer *tf, char *err, size_t errlen)
{
    static parser ps_zero;
    parser ps = ps_zero;
    size_t pos = 0;

    ps.geom = g;

    ps.err = err;
    ps.errlen = errlen;
    if (err != NULL && errlen > 0)
        err[0] = '\0';
    if (tf == NULL || (text == NULL && len > 0) || !isfinite(vmin) || !isfinite(vmax) ||
        !(vmin < vmax)) {
        if (err != NULL && errlen > 0)
            snprintf(err, errlen, "invalid arguments");
        return -1;
    }
    ps.vmin = vmin;
    ps.vmax = vmax;
    ps.tf.mode = DCTVOL_MODE_COMPOSITE;
    ps.tf.shading = 1;
    ps.tf.ambient = 0.3f;
    ps.tf.diffuse = 0.7f;
    ps.tf.specular = 0.2f;
    ps.tf.shininess = 16.0f;

    while (pos < len) {
        const char *nl = (const char *)memchr(text + pos, '\n', len - pos);
        size_t end = nl ? (size_t)(nl - text) : len;
        ps.line++;
        if (one_line(&ps, text + pos, end - pos) != 0)
            return -1;
        pos = nl ? end + 1 : len;
    }

    if (ps.tf.nalpha == 0) {
        if (ps.tf.mode == DCTVOL_MODE_COMPOSITE) {
            ps.line++;
            return fail(&ps, "end of text: no alpha point (composite mode needs an \"alpha "
                             "VALUE A\" line)");
        }
        ps.tf.nalpha = 1;
        ps.tf.alpha[0].value = 0;
        ps.tf.alpha[0].alpha = 1;
    }
    if (ps.tf.ncolor == 0) {
        ps.tf.ncolor = 1;
        ps.tf.color[0].value = 0;
        ps.tf.color[0].rgb[0] = ps.tf.color[0].rgb[1] = ps.tf.color[0].rgb[2] = 1;
    }
    *tf = ps.tf;
    return 0;
}

int tool_tf_parse(const char *text, size_t len, dctvol_transfer *tf, char *err, size_t errlen)
{
    return tool_tf_parse_range(text, len, 0.0, 1.0, tf, err, errlen);
}

/* ---- presets ------------------------------------------------------------------------ */

/*
 * Value positions are fractions of the type's value range [vmin, vmax]
 * (0..4095 for 12-bit data, 0..255 for 8-bit, -2048..2047 for 12-bit i16),
 * so that one preset serves data of any bit depth. The CT presets were set
 * on the two CT volumes of ../shared/data, whose tissues sit at different
 * fractions: the 12-bit pelvis (Hounsfield-like, water near 1000 = 0.244:
 * air below 130, fat about 900, muscle 1040, bone 1200..2550, i.e. up to
 * 0.62) and the 8-bit CT head (air 0..20, soft tissue 80..87 = 0.31..0.34,
 * bone 150..255 = 0.6..1). Skin is taken between air and fat (0.08..0.2 on
 * both); bone from 0.33, just above the head's soft tissue, which on the
 * pelvis (0.33 = 1351) keeps the bone and drops the soft tissue. A thin
 * translucent layer classified per voxel aliases into rings on large smooth
 * surfaces, so translucent skin is a low plateau over the whole soft-tissue
 * range, left to the gradient weighting to thin out.
 */
typedef struct preset {
    const char *name, *desc, *text;
} preset;

static const preset presets[] = {
    {"ct-bone", "CT: opaque bone surfaces",
     "# ct-bone: bone surfaces of CT (fractions of the value range;\n"
     "# 12-bit CT: 0.33 = 1351, 0.45 = 1843; 8-bit CT head: 0.33 = 84)\n"
     "units fraction\n"
     "alpha 0.33 0\n"
     "alpha 0.45 0.9\n"
     "color 0.33 0.80 0.62 0.45\n"
     "color 0.55 1.00 0.96 0.88\n"
     "gradient on 0.04\n"
     "shading on\n"
     "ambient 0.25\n"
     "diffuse 0.75\n"
     "specular 0.25\n"
     "shininess 20\n"},
    {"ct-skin", "CT: opaque skin surface",
     "# ct-skin: the air/skin boundary of CT (between air and fat)\n"
     "units fraction\n"
     "alpha 0.08 0\n"
     "alpha 0.16 0.9\n"
     "color 0.08 0.90 0.66 0.52\n"
     "color 0.30 0.95 0.80 0.68\n"
     "gradient on 0.04\n"
     "shading on\n"
     "ambient 0.25\n"
     "diffuse 0.75\n"
     "specular 0.15\n"
     "shininess 12\n"},
    {"ct-bone-skin", "CT: translucent skin over opaque bone",
     "# ct-bone-skin: translucent skin and soft tissue (thinned to their\n"
     "# boundaries by the gradient weighting) over opaque bone\n"
     "units fraction\n"
     "alpha 0.08 0\n"
     "alpha 0.20 0.04\n"
     "alpha 0.30 0.04\n"
     "alpha 0.33 0\n"
     "alpha 0.45 0.9\n"
     "color 0.08 0.95 0.60 0.45\n"
     "color 0.20 1.00 0.72 0.58\n"
     "color 0.33 0.85 0.72 0.55\n"
     "color 0.55 1.00 0.97 0.90\n"
     "gradient on 0.1\n"
     "shading on\n"
     "ambient 0.25\n"
     "diffuse 0.75\n"
     "specular 0.25\n"
     "shininess 20\n"},
    {"mri-brain", "T1 MRI: white matter as a translucent cloud through the scalp",
     "# mri-brain: T1-weighted MRI (8-bit Colin 27: background 0..15, grey\n"
     "# matter about 70..95, white matter 100..120, scalp up to 160). The\n"
     "# scalp shares the white matter's values but is thin, so a narrow band\n"
     "# of low opacity without gradient weighting shows the thick white\n"
     "# matter through an almost clear scalp. On a .dcv, dctvol-render places\n"
     "# the band by the file's histogram instead (--help: MRI presets); these\n"
     "# fractions are what that gives on Colin 27.\n"
     "units fraction\n"
     "alpha 0.40 0\n"
     "alpha 0.44 0.18\n"
     "alpha 0.47 0.18\n"
     "alpha 0.49 0\n"
     "color 0.40 0.95 0.80 0.70\n"
     "color 0.47 1.00 0.95 0.90\n"
     "gradient off\n"
     "shading on\n"
     "ambient 0.35\n"
     "diffuse 0.65\n"
     "specular 0.2\n"
     "shininess 16\n"},
    {"mri-head", "T1 MRI: the head's surface (skin), opaque",
     "# mri-head: T1-weighted MRI, the boundary between the background and the\n"
     "# head. On a .dcv, dctvol-render places it by the file's histogram\n"
     "# (--help: MRI presets); these fractions are what that gives on Colin 27.\n"
     "units fraction\n"
     "alpha 0.086 0\n"
     "alpha 0.173 0.9\n"
     "color 0.086 0.85 0.62 0.50\n"
     "color 0.447 0.98 0.84 0.72\n"
     "gradient on 0.02\n"
     "shading on\n"
     "ambient 0.25\n"
     "diffuse 0.75\n"
     "specular 0.15\n"
     "shininess 12\n"},
    {"mip", "maximum intensity projection, an automatic window (.dcv) or the value range",
     "# mip: maximum intensity projection. Without a mip-window line, on a .dcv\n"
     "# black is the 0.5th percentile of the 8^3 blocks' means (the DC section)\n"
     "# and white the largest macro-block maximum (the index); on raw input the\n"
     "# whole value range.\n"
     "mode mip\n"},
    {"ct-phantom", "the CT-like phantom: translucent skull, vessels and the bone rod",
     "# ct-phantom: the CT-like phantom of dctvol-phantom-raw --kind ct (HU + 1024\n"
     "# at 12 bits: vessels 300 and 350 HU = 0.32..0.34, skull 1100 HU = 0.52,\n"
     "# rod 1400 HU = 0.59; the noise is +-20 HU = +-0.005)\n"
     "units fraction\n"
     "alpha 0.316 0\n"
     "alpha 0.321 0.9\n"
     "alpha 0.342 0.9\n"
     "alpha 0.347 0\n"
     "alpha 0.47 0\n"
     "alpha 0.50 0.05\n"
     "alpha 0.54 0.05\n"
     "alpha 0.56 0\n"
     "alpha 0.575 0\n"
     "alpha 0.585 0.95\n"
     "color 0.32 0.90 0.15 0.10\n"
     "color 0.345 0.90 0.15 0.10\n"
     "color 0.48 0.60 0.75 1.00\n"
     "color 0.55 0.60 0.75 1.00\n"
     "color 0.58 1.00 0.98 0.92\n"
     "gradient on 0.04\n"
     "shading on\n"
     "ambient 0.3\n"
     "diffuse 0.7\n"
     "specular 0.3\n"
     "shininess 24\n"},
    {"phantom", "the built-in phantom: translucent skull, opaque inner parts",
     "# phantom: the Shepp-Logan phantom of dctvol-phantom-raw (skull at 1,\n"
     "# brain 0.2, ellipsoid 5 and the small tumours 0.3, ventricles 0)\n"
     "units fraction\n"
     "alpha 0.24 0\n"
     "alpha 0.28 0.8\n"
     "alpha 0.34 0.8\n"
     "alpha 0.38 0\n"
     "alpha 0.85 0\n"
     "alpha 0.95 0.06\n"
     "color 0.24 1.00 0.55 0.20\n"
     "color 0.38 1.00 0.75 0.30\n"
     "color 0.85 0.70 0.82 1.00\n"
     "gradient on 0.04\n"
     "shading on\n"
     "ambient 0.3\n"
     "diffuse 0.7\n"
     "specular 0.3\n"
     "shininess 24\n"},
    /* The CT presets in Hounsfield units, for volumes whose geometry block
     * says HU (dctvol-render takes them for ct-bone, ct-skin and
     * ct-bone-skin there). Tissue values after Buzug, Computed Tomography
     * (Springer 2008), p. 475: air -1000, fat -100..-50, water 0, soft
     * tissue 20..65, bone 700..3000 (cancellous bone about +300). The
     * points are the fraction presets' on the 12-bit pelvis (water near
     * 1000 = 0 HU), rounded: skin between air and fat, bone from 300. */
    {"ct-bone-hu", "CT in HU: opaque bone surfaces",
     "# ct-bone-hu: bone surfaces of CT, in Hounsfield units\n"
     "units HU\n"
     "alpha 300 0\n"
     "alpha 800 0.9\n"
     "color 300 0.80 0.62 0.45\n"
     "color 1250 1.00 0.96 0.88\n"
     "gradient on 164\n"
     "shading on\n"
     "ambient 0.25\n"
     "diffuse 0.75\n"
     "specular 0.25\n"
     "shininess 20\n"},
    {"ct-skin-hu", "CT in HU: opaque skin surface",
     "# ct-skin-hu: the air/skin boundary of CT (between air and fat), in HU\n"
     "units HU\n"
     "alpha -700 0\n"
     "alpha -350 0.9\n"
     "color -700 0.90 0.66 0.52\n"
     "color 200 0.95 0.80 0.68\n"
     "gradient on 164\n"
     "shading on\n"
     "ambient 0.25\n"
     "diffuse 0.75\n"
     "specular 0.15\n"
     "shininess 12\n"},
    {"ct-bone-skin-hu", "CT in HU: translucent skin over opaque bone",
     "# ct-bone-skin-hu: translucent skin and soft tissue over opaque bone, in HU\n"
     "units HU\n"
     "alpha -700 0\n"
     "alpha -200 0.04\n"
     "alpha 200 0.04\n"
     "alpha 300 0\n"
     "alpha 800 0.9\n"
     "color -700 0.95 0.60 0.45\n"
     "color -200 1.00 0.72 0.58\n"
     "color 300 0.85 0.72 0.55\n"
     "color 1250 1.00 0.97 0.90\n"
     "gradient on 410\n"
     "shading on\n"
     "ambient 0.25\n"
     "diffuse 0.75\n"
     "specular 0.25\n"
     "shininess 20\n"},
};

int tool_tf_preset_at(unsigned k, const char **name, const char **desc, const char **text)
{
    if (k >= sizeof presets / sizeof presets[0])
        return -1;
    if (name)
        *name = presets[k].name;
    if (desc)
        *desc = presets[k].desc;
    if (text)
        *text = presets[k].text;
    return 0;
}

const char *tool_tf_preset(const char *name)
{
    size_t k;
    for (k = 0; k < sizeof presets / sizeof presets[0]; k++)
        if (strcmp(presets[k].name, name) == 0)
            return presets[k].text;
    return NULL;
}
