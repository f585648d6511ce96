/* NumPy .npy files (format versions 1-3): a real numeric array of 1 or 2 dimensions.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/bigmem.h"
#include "core/error_internal.h"
#include "io/io_internal.h"

typedef struct {
    char kind;      /* 'f', 'i', 'u' */
    size_t size;    /* bytes per element */
    int big_endian; /* stored order */
    int fortran;    /* column-major */
    size_t dims[2]; /* (n) is stored as (n, 1) */
    int rank;
} reb__npy_header;

/* The value of 'key' in the header dict: pointer just after "'key':" and blanks, or NULL. */
static const char *reb__npy_field(const char *h, const char *key)
{
    char pat[32];
    snprintf(pat, sizeof pat, "'%s'", key);
    const char *p = strstr(h, pat);
    if (!p) {
        snprintf(pat, sizeof pat, "\"%s\"", key);
        if (!(p = strstr(h, pat))) return NULL;
    }
    p += strlen(pat);
    while (*p == ' ')
        p++;
    if (*p++ != ':') return NULL;
    while (*p == ' ')
        p++;
    return p;
}

static int reb__npy_parse(const char *path, const char *h, reb__npy_header *hd)
{
    const char *d = reb__npy_field(h, "descr"), *fo = reb__npy_field(h, "fortran_order"),
               *sh = reb__npy_field(h, "shape");
    if (!d || !fo || !sh)
        return reb__error(REB_EFORMAT, "%s: .npy header lacks descr, fortran_order or shape", path);
    /* descr: '<f8', '|u1', ... (structured dtypes are lists and are refused) */
    char q = *d;
    if ((q != '\'' && q != '"') || !d[1] || !d[2] || !d[3])
        return reb__error(REB_EFORMAT, "%s: .npy dtype is not a plain number type", path);
    char order = d[1];
    hd->kind = d[2];
    char *end;
    unsigned long sz = strtoul(d + 3, &end, 10);
    if (*end != q || !strchr("<>|=", order) || !strchr("fiu", hd->kind) ||
        !(sz == 1 || sz == 2 || sz == 4 || sz == 8) || (hd->kind == 'f' && sz < 4))
        return reb__error(REB_EFORMAT, "%s: .npy dtype %.6s is not a real number type this reader handles",
                          path, d);
    hd->size = (size_t)sz;
    /* '=' is native order; like the raw files, rebsim assumes a little-endian host otherwise */
    hd->big_endian = order == '>';
    if (strncmp(fo, "True", 4) == 0)
        hd->fortran = 1;
    else if (strncmp(fo, "False", 5) == 0)
        hd->fortran = 0;
    else
        return reb__error(REB_EFORMAT, "%s: .npy fortran_order is neither True nor False", path);
    if (*sh != '(') return reb__error(REB_EFORMAT, "%s: .npy shape is not a tuple", path);
    const char *p = sh + 1;
    hd->rank = 0;
    for (;;) {
        while (*p == ' ' || *p == ',')
            p++;
        if (*p == ')') break;
        unsigned long long v = strtoull(p, &end, 10);
        if (end == p) return reb__error(REB_EFORMAT, "%s: .npy shape is malformed", path);
        if (hd->rank == 2) return reb__error(REB_EFORMAT, "%s: .npy array has more than 2 dimensions", path);
        hd->dims[hd->rank++] = (size_t)v;
        p = end;
    }
    if (hd->rank == 0) return reb__error(REB_EFORMAT, "%s: .npy array is a scalar, not a signal", path);
    if (hd->rank == 1) hd->dims[1] = 1;
    return REB_OK;
}

static double reb__npy_value(const unsigned char *p, const reb__npy_header *hd)
{
    unsigned char b[8];
    for (size_t i = 0; i < hd->size; i++)
        b[i] = p[hd->big_endian ? hd->size - 1 - i : i];
    /* b is little-endian now; assemble integers portably, floats through the shared helpers */
    uint64_t u = 0;
    for (size_t i = hd->size; i-- > 0;)
        u = u << 8 | b[i];
    if (hd->kind == 'f') return hd->size == 4 ? (double)reb__le_f32(b) : reb__le_f64(b);
    if (hd->kind == 'u') return (double)u;
    if (hd->size < 8 && (u >> (8 * hd->size - 1)) & 1) u |= ~(uint64_t)0 << (8 * hd->size); /* sign */
    int64_t s;
    memcpy(&s, &u, sizeof s);
    return (double)s;
}

int reb__read_npy(const char *path, const reb_read_options *opt, double **x, size_t *n, double *fs_hz,
                  reb__read_info *ri)
{
    char eb[128];
    unsigned char pre[12];
    char *h = NULL;
    unsigned char *raw = NULL;
    double *y = NULL, *t = NULL;
    int rc = REB_OK;
    FILE *f = fopen(path, "rb");
    if (!f) return reb__error(REB_EIO, "cannot open '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    if (fread(pre, 1, 10, f) != 10 || memcmp(pre, "\x93NUMPY", 6) != 0) {
        rc = reb__error(REB_EFORMAT, "%s: not a NumPy .npy file", path);
        goto done;
    }
    size_t hlen = (size_t)pre[8] | (size_t)pre[9] << 8;
    if (pre[6] >= 2) {
        if (fread(pre + 10, 1, 2, f) != 2) {
            rc = reb__error(REB_EFORMAT, "%s: truncated .npy header", path);
            goto done;
        }
        hlen |= (size_t)pre[10] << 16 | (size_t)pre[11] << 24;
    }
    if (hlen > (1u << 20) || !(h = reb__malloc_array(hlen + 1, 1))) {
        rc = hlen > (1u << 20) ? reb__error(REB_EFORMAT, "%s: .npy header of %zu bytes", path, hlen)
                               : REB_ENOMEM;
        goto done;
    }
    if (fread(h, 1, hlen, f) != hlen) {
        rc = reb__error(REB_EFORMAT, "%s: truncated .npy header", path);
        goto done;
    }
    h[hlen] = '\0';
    reb__npy_header hd;
    if ((rc = reb__npy_parse(path, h, &hd)) != REB_OK) goto done;

    /* samples along the longer axis; the shorter one numbers the channels (rows win a tie, as in
     * t, force, resp = np.load(f)) */
    const size_t r = hd.dims[0], c = hd.dims[1];
    const int rows_are_channels = r <= c;
    const size_t total = rows_are_channels ? c : r, nch = rows_are_channels ? r : c;
    if (total == 0 || nch == 0) {
        rc = reb__error(REB_ENODATA, "%s: the array is empty", path);
        goto done;
    }
    if (nch > SIZE_MAX / total || nch * total > SIZE_MAX / hd.size) {
        rc = reb__error(REB_EFORMAT, "%s: .npy shape (%zu x %zu) is too large to exist", path, r, c);
        goto done;
    }
    const size_t bytes = nch * total * hd.size;
    /* the header's claim against the file before anything is allocated for it */
    struct stat st;
    long at = ftell(f);
    if (fstat(fileno(f), &st) != 0 || at < 0) {
        rc = reb__error(REB_EIO, "cannot read '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
        goto done;
    }
    const uint64_t avail = (uint64_t)st.st_size > (uint64_t)at ? (uint64_t)st.st_size - (uint64_t)at : 0;
    if (avail != (uint64_t)bytes) {
        rc = reb__error(REB_EFORMAT,
                        "%s: %s: the shape (%zu x %zu) of %zu-byte values needs %zu bytes of data, the file holds "
                        "%llu",
                        path, avail < (uint64_t)bytes ? "truncated" : "size mismatch", r, c, hd.size, bytes,
                        (unsigned long long)avail);
        goto done;
    }
    if (!(raw = reb__big_malloc_array(bytes, 1))) {
        rc = REB_ENOMEM;
        goto done;
    }
    if (fread(raw, 1, bytes, f) != bytes) {
        rc = reb__error(REB_EFORMAT, "%s: truncated: the data are shorter than the shape (%zu x %zu) says",
                        path, r, c);
        goto done;
    }
    /* element (sample i, channel k) in the stored order */
#define REB__NPY_AT(i, k)                                                                                    \
    reb__npy_value(raw + hd.size * (rows_are_channels ? (hd.fortran ? (i)*r + (k) : (k)*c + (i))             \
                                                      : (hd.fortran ? (k)*r + (i) : (i)*c + (k))),           \
                   &hd)
    /* With several channels, channel 0 is time when it is finite, increasing and uniform: then the
     * rate comes from it and the value channels are counted after it (as in a text table). */
    double file_fs = 0;
    int has_time = 0;
    if (nch >= 2 && total >= 2) {
        if (!(t = reb__big_malloc_array(total, sizeof *t))) {
            rc = REB_ENOMEM;
            goto done;
        }
        for (size_t i = 0; i < total; i++)
            t[i] = REB__NPY_AT(i, 0);
        size_t bad;
        int why = reb__uniform_time(t, total, 1, &bad, &file_fs);
        if (why == REB__TIME_BAD_STEP) {
            rc = reb__error(REB_EFORMAT,
                            "%s: channel 0 looks like time but its time step %.3g s is too small to give a sampling "
                            "rate (1 / step is not a finite number)",
                            path, (t[total - 1] - t[0]) / (double)(total - 1));
            goto done;
        }
        has_time = why == REB__TIME_OK;
        if (!has_time) file_fs = 0;
    }
    if (opt->channel >= nch - (size_t)has_time) {
        rc = reb__error(REB_ERANGE, "%s: channel %zu requested but the array has %zu (0-based%s)", path,
                        opt->channel, nch - (size_t)has_time, has_time ? ", time row not counted" : "");
        goto done;
    }
    const size_t ch = opt->channel + (size_t)has_time;
    size_t i0, cnt;
    if ((rc = reb__region(path, opt, file_fs, total, fs_hz, &i0, &cnt, &y)) != REB_OK) goto done;
    for (size_t i = 0; i < cnt; i++)
        y[i] = REB__NPY_AT(i0 + i, ch);
#undef REB__NPY_AT
    *x = y;
    *n = cnt;
    ri->first = i0;
    ri->channels = nch - (size_t)has_time;
    y = NULL;
done:
    free(t);
    free(y);
    free(raw);
    free(h);
    fclose(f);
    return rc;
}
