#include "laws/gmr_model.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/vi_error.h"

unsigned long vi_crc32(unsigned long crc, const unsigned char *data, size_t n)
{
    crc = ~crc & 0xFFFFFFFFul;
    for (size_t i = 0; i < n; ++i) {
        crc ^= data[i];
        for (int b = 0; b < 8; ++b) crc = (crc & 1ul) ? (crc >> 1) ^ 0xEDB88320ul : crc >> 1;
    }
    return ~crc & 0xFFFFFFFFul;
}

typedef struct {
    const char *text, *end, *name;
    const char *line; /* start of the current line */
    const char *at;   /* parse position within it */
    int line_no;
    char *err;
    size_t err_size;
} parser;

static int fail(parser *p, int code, const char *what)
{
    snprintf(p->err, p->err_size, "%s:%d: %s", p->name, p->line_no, what);
    return code;
}

/* Moves to the next line; false at the end of the text. */
static int next_line(parser *p)
{
    if (p->line_no > 0) {
        const char *nl = memchr(p->line, '\n', (size_t)(p->end - p->line));
        if (!nl) return 0;
        p->line = nl + 1;
    }
    if (p->line >= p->end) return 0;
    p->line_no++;
    p->at = p->line;
    return 1;
}

static const char *line_end(const parser *p)
{
    const char *nl = memchr(p->line, '\n', (size_t)(p->end - p->line));
    return nl ? nl : p->end;
}

/* Reads the next whitespace-separated word of the line into buf; false if none. */
static int word(parser *p, char *buf, size_t cap)
{
    const char *e = line_end(p);
    while (p->at < e && (*p->at == ' ' || *p->at == '\t' || *p->at == '\r')) p->at++;
    const char *s = p->at;
    while (p->at < e && *p->at != ' ' && *p->at != '\t' && *p->at != '\r') p->at++;
    const size_t n = (size_t)(p->at - s);
    if (n == 0 || n >= cap) return 0;
    memcpy(buf, s, n);
    buf[n] = '\0';
    return 1;
}

static int at_line_end(parser *p)
{
    const char *e = line_end(p);
    while (p->at < e && (*p->at == ' ' || *p->at == '\t' || *p->at == '\r')) p->at++;
    return p->at == e;
}

/* "KEY v1 ... vn" with n finite numbers, nothing else on the line. */
static int numbers_line(parser *p, const char *key, double *v, int n)
{
    char buf[64], msg[160];
    if (!next_line(p)) {
        snprintf(msg, sizeof msg, "file ends where '%s' was expected (truncated?)", key);
        return fail(p, VI_E_ARG, msg);
    }
    if (!word(p, buf, sizeof buf) || strcmp(buf, key) != 0) {
        snprintf(msg, sizeof msg, "expected '%s'", key);
        return fail(p, VI_E_ARG, msg);
    }
    for (int i = 0; i < n; ++i) {
        if (!word(p, buf, sizeof buf)) {
            snprintf(msg, sizeof msg, "'%s' needs %d numbers, found %d", key, n, i);
            return fail(p, VI_E_ARG, msg);
        }
        char *e = NULL;
        errno = 0;
        v[i] = strtod(buf, &e);
        if (*e != '\0' || errno == ERANGE) {
            snprintf(msg, sizeof msg, "'%s' value %d: '%s' is not a number", key, i + 1, buf);
            return fail(p, VI_E_ARG, msg);
        }
        if (v[i] != v[i] || v[i] - v[i] != 0.0) {
            snprintf(msg, sizeof msg, "'%s' value %d is not finite", key, i + 1);
            return fail(p, VI_E_NONFINITE, msg);
        }
    }
    if (!at_line_end(p)) {
        snprintf(msg, sizeof msg, "'%s' has more than %d numbers", key, n);
        return fail(p, VI_E_ARG, msg);
    }
    return VI_OK;
}

static int integer_line(parser *p, const char *key, int lo, int hi, int *out)
{
    double v;
    const int rc = numbers_line(p, key, &v, 1);
    if (rc != VI_OK) return rc;
    if (!(v >= lo && v <= hi) || v != floor(v)) { /* range first: (int)v of a huge v is undefined */
        char msg[128];
        snprintf(msg, sizeof msg, "'%s' must be an integer in [%d, %d]", key, lo, hi);
        return fail(p, VI_E_ARG, msg);
    }
    *out = (int)v;
    return VI_OK;
}

/* keep (may be NULL) gets the model's parameters as read, before vi_gmr_init derives the model from them */
static int parse(const char *text, size_t n, const char *name, vi_gmr_model *m, vi_gmr_params *keep, char *err,
                 size_t err_size)
{
    parser p = {text, text + n, name, text, text, 0, err, err_size};
    char buf[64], msg[192];
    if (err_size) err[0] = '\0';

    /* the checksum line is the last non-empty line; it covers every byte before it */
    const char *end = text + n;
    while (end > text && (end[-1] == '\n' || end[-1] == '\r' || end[-1] == ' ')) end--;
    const char *last = end;
    while (last > text && last[-1] != '\n') last--;
    if ((size_t)(end - last) != 14 || strncmp(last, "crc32 ", 6) != 0) {
        snprintf(err, err_size, "%s: no 'crc32 HHHHHHHH' line at the end (truncated?)", name);
        return VI_E_ARG;
    }
    char hex[9];
    memcpy(hex, last + 6, 8);
    hex[8] = '\0';
    char *e = NULL;
    const unsigned long carried = strtoul(hex, &e, 16);
    if (*e != '\0') {
        snprintf(err, err_size, "%s: crc32 '%s' is not 8 hex digits", name, hex);
        return VI_E_ARG;
    }
    const unsigned long actual = vi_crc32(0, (const unsigned char *)text, (size_t)(last - text));
    if (carried != actual) {
        snprintf(err, err_size, "%s: checksum mismatch (file says %08lx, content is %08lx): corrupted or edited", name,
                 carried, actual);
        return VI_E_CRC;
    }
    p.end = last;

    if (!next_line(&p) || !word(&p, buf, sizeof buf) || strcmp(buf, "varimp-gmr") != 0)
        return fail(&p, VI_E_ARG, "not a varimp GMR model (first line must be 'varimp-gmr 1')");
    if (!word(&p, buf, sizeof buf) || strcmp(buf, "1") != 0 || !at_line_end(&p))
        return fail(&p, VI_E_UNSUPPORTED, "unsupported model format version (this build reads version 1)");

    static vi_gmr_params params; /* ~18 KiB; init-time only */
    memset(&params, 0, sizeof params);
    int rc = integer_line(&p, "input_dim", 1, VI_GMR_MAX_INPUT, &params.input_dim);
    if (rc != VI_OK) return rc;
    const int din = params.input_dim, dj = din + VI_GMR_OUTPUT;
    if (!next_line(&p) || !word(&p, buf, sizeof buf) || strcmp(buf, "input") != 0)
        return fail(&p, VI_E_ARG, "expected 'input' with one name per input");
    for (int i = 0; i < din; ++i)
        if (!word(&p, buf, sizeof buf)) return fail(&p, VI_E_ARG, "'input' names fewer inputs than input_dim");
    if (!at_line_end(&p)) return fail(&p, VI_E_ARG, "'input' names more inputs than input_dim");
    if (!next_line(&p) || !word(&p, buf, sizeof buf) || strcmp(buf, "output") != 0 || !word(&p, buf, sizeof buf) ||
        strcmp(buf, "chol_lower_rowwise") != 0 || !at_line_end(&p))
        return fail(&p, VI_E_ARG, "expected 'output chol_lower_rowwise'");
    if ((rc = integer_line(&p, "components", 1, VI_GMR_MAX_COMPONENTS, &params.components)) != VI_OK) return rc;
    if ((rc = numbers_line(&p, "l_diag_min", &params.l_diag_min, 1)) != VI_OK) return rc;
    if ((rc = numbers_line(&p, "cond_max", &params.cond_max, 1)) != VI_OK) return rc;
    if ((rc = numbers_line(&p, "eig_max", &params.eig_max, 1)) != VI_OK) return rc;
    const int header_line = p.line_no;
    int component_line[VI_GMR_MAX_COMPONENTS];
    for (int k = 0; k < params.components; ++k) {
        int index;
        if ((rc = integer_line(&p, "component", 1, VI_GMR_MAX_COMPONENTS, &index)) != VI_OK) return rc;
        component_line[k] = p.line_no;
        if (index != k + 1) return fail(&p, VI_E_ARG, "components must be numbered 1, 2, ... in order");
        if ((rc = numbers_line(&p, "weight", &params.weight[k], 1)) != VI_OK) return rc;
        if ((rc = numbers_line(&p, "mean", params.mean[k], dj)) != VI_OK) return rc;
        if ((rc = numbers_line(&p, "covariance", params.cov[k], dj * dj)) != VI_OK) return rc;
    }
    if (next_line(&p) && !at_line_end(&p)) return fail(&p, VI_E_ARG, "unexpected content after the last component");

    int bad = -1;
    rc = vi_gmr_init(m, &params, &bad);
    if (rc != VI_OK) {
        if (bad >= 0) {
            p.line_no = component_line[bad];
            snprintf(msg, sizeof msg, "component %d: %s", bad + 1,
                     rc == VI_E_NONFINITE ? "a value is not finite"
                                          : "weight <= 0, or covariance not symmetric or not positive definite");
        } else {
            p.line_no = header_line;
            snprintf(msg, sizeof msg, "%s",
                     rc == VI_E_RANGE ? "the component weights do not sum to 1 (within 1e-9)"
                                      : "l_diag_min, cond_max or eig_max out of range");
        }
        return fail(&p, rc, msg);
    }
    if (keep) *keep = params;
    return VI_OK;
}

int vi_gmr_model_parse(const char *text, size_t n, const char *name, vi_gmr_model *m, char *err, size_t err_size)
{
    return parse(text, n, name, m, NULL, err, err_size);
}

int vi_gmr_model_load(const char *path, vi_gmr_model *m, char *err, size_t err_size)
{
    return vi_gmr_model_load_params(path, m, NULL, err, err_size);
}

int vi_gmr_model_load_params(const char *path, vi_gmr_model *m, vi_gmr_params *params, char *err, size_t err_size)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        snprintf(err, err_size, "%s: cannot open: %s", path, strerror(errno));
        return VI_E_SYS;
    }
    static char text[VI_GMR_MODEL_MAX_BYTES + 1];
    const size_t n = fread(text, 1, sizeof text, f);
    const int read_error = ferror(f);
    fclose(f);
    if (read_error) {
        snprintf(err, err_size, "%s: read error", path);
        return VI_E_SYS;
    }
    if (n > VI_GMR_MODEL_MAX_BYTES) {
        snprintf(err, err_size, "%s: larger than %d bytes", path, VI_GMR_MODEL_MAX_BYTES);
        return VI_E_ARG;
    }
    return parse(text, n, path, m, params, err, err_size);
}
