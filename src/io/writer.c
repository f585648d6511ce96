/* Streaming array writers (WAV float, raw f32, CSV, MAT v5) and output sets, all atomic: data go to
 * a temporary in the destination folder that is renamed only on commit.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <sndfile.h>

#include "core/error_internal.h"
#include "io/io_internal.h"

#define REB__F32_BLOCK 2048 /* frames*channels converted per fwrite */
/* Bytes a writer hands to the kernel between two writeback starts (reb__writeback_start). */
#define REB__WRITEBACK_BYTES ((size_t)32 << 20)

enum { REB__W_OPEN = 0, REB__W_FINISHED, REB__W_PUBLISHED, REB__W_FAILED };

struct reb_writer {
    reb_out_format fmt;
    size_t nch, frames;
    double fs_hz;
    char *path, *tmp, *name;
    int fd;              /* WAV: descriptor under libsndfile; -1 when closed or owned by fp */
    FILE *fp;            /* F32, CSV */
    SNDFILE *sf;         /* WAV */
    double *buf;         /* MAT: all frames, interleaved, until commit */
    size_t cap;          /* MAT: capacity of buf in values */
    unsigned char *fbuf; /* F32: conversion block */
    int state, in_set;
    size_t unsynced;     /* bytes written since the last writeback start (estimate for CSV) */
    int err_code; /* the failure that made state FAILED, replayed by commit */
    char err_msg[256];
};

static const char *const reb__out_names[] = {"wav", "f32", "csv", "mat"};
static const char *const reb__out_exts[] = {".wav", ".f32", ".csv", ".mat"};

/* The format named name (case-insensitive): 1 with *f set, 0 when none is. */
static int reb__out_lookup(const char *name, reb_out_format *f)
{
    for (int i = 0; i < 4; i++)
        if (reb__strcasecmp(name, reb__out_names[i]) == 0) {
            *f = (reb_out_format)i;
            return 1;
        }
    return 0;
}

int reb_out_format_parse(const char *name, reb_out_format *f)
{
    assert(name && f);
    if (reb__out_lookup(name, f)) return REB_OK;
    return reb__error(REB_EINVAL, "unknown output format '%s' (wav, f32, csv, mat)", name);
}

const char *reb_out_format_ext(reb_out_format f)
{
    assert((unsigned)f <= (unsigned)REB_OUT_MAT);
    return reb__out_exts[f];
}

int reb_out_format_from_path(const char *path, reb_out_format *f)
{
    assert(path && f);
    if (reb__out_lookup(reb__path_ext(path), f)) return REB_OK;
    return reb__error(REB_EINVAL, "output '%s': unknown extension (.wav, .f32, .csv, .mat)", path);
}

static int reb__valid_mat_name(const char *s)
{
    size_t n = strlen(s);
    if (n == 0 || n > 63) return 0;
    if (!((s[0] >= 'A' && s[0] <= 'Z') || (s[0] >= 'a' && s[0] <= 'z'))) return 0;
    for (size_t i = 1; i < n; i++) {
        char c = s[i];
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'))
            return 0;
    }
    return 1;
}

/* Why a libsndfile call failed: the system's reason when it was one (the errno just after the
 * call; libsndfile's own text reads "System error : No space left on device."), else its text. */
static const char *reb__sf_reason(SNDFILE *sf, int sys_errno, char *buf, size_t len)
{
    if (sf_error(sf) == SF_ERR_SYSTEM && sys_errno) return reb__strerror(sys_errno, buf, len);
    snprintf(buf, len, "%s", sf_strerror(sf));
    size_t n = strlen(buf);
    while (n && (buf[n - 1] == '.' || buf[n - 1] == '\n')) buf[--n] = '\0';
    return buf;
}

static int reb__fail(reb_writer *w, int rc)
{
    w->state = REB__W_FAILED;
    w->err_code = rc;
    snprintf(w->err_msg, sizeof w->err_msg, "%s", reb_last_error());
    return rc;
}

/* The CSV header: name as is when it already names every channel, else name_0,name_1,... */
static int reb__csv_header(reb_writer *w)
{
    size_t commas = 0;
    for (const char *p = w->name; *p; p++)
        commas += *p == ',';
    int bad = 0;
    if (w->nch == 1 || commas == w->nch - 1)
        bad = fprintf(w->fp, "%s\n", w->name) < 0;
    else
        for (size_t c = 0; c < w->nch && !bad; c++)
            bad = fprintf(w->fp, "%s%s_%zu", c ? "," : "", w->name, c) < 0 ||
                  (c + 1 == w->nch && fputc('\n', w->fp) == EOF);
    return bad ? reb__error(REB_EIO, "cannot write '%s'", w->path) : REB_OK;
}

/* ---- MAT v5 written directly (MathWorks "MAT-File Format", level 5), so that one channel streams
 * to disk in bounded memory: matio can only write a variable whole. Native byte order (the
 * header's endian indicator tells readers). Every size field is 32-bit: a double variable holds
 * at most (2^32 - 1 - overhead) / 8 values. */
#define REB__MI_INT8 1u
#define REB__MI_INT32 5u
#define REB__MI_UINT32 6u
#define REB__MI_DOUBLE 9u
#define REB__MI_MATRIX 14u
#define REB__MX_DOUBLE_CLASS 6u

static size_t reb__pad8(size_t n)
{
    return (n + 7u) & ~(size_t)7u;
}

/* Bytes of a miMATRIX element's content before its data (flags, dimensions, name, data tag). */
static size_t reb__mat5_overhead(const char *name)
{
    return 16 + 16 + 8 + reb__pad8(strlen(name)) + 8;
}

size_t reb_out_format_max_frames(reb_out_format f, size_t n_channels)
{
    assert(n_channels > 0);
    switch (f) {
    case REB_OUT_WAV: return (size_t)(UINT32_MAX - 64u) / 4u / n_channels; /* RIFF sizes are 32-bit */
    case REB_OUT_MAT:
        /* MATLAB reads level-5 variables up to 2^31 - 1 bytes (the format's fields would allow
         * 4 GiB); the longest valid name (63 characters) sets the overhead */
        return (size_t)(INT32_MAX - 16 - 16 - 8 - 64 - 8) / 8u / n_channels;
    default: return SIZE_MAX / n_channels;
    }
}

static int reb__close_stream(FILE **fp, const char *path);

static int reb__put_u32s(FILE *fp, const uint32_t *v, size_t n)
{
    return fwrite(v, sizeof *v, n, fp) == n ? 0 : -1;
}

/* Tag, flags, dimensions, name and data tag of a rows x cols double matrix: the data follow. */
static int reb__mat5_begin(FILE *fp, const char *name, size_t rows, size_t cols)
{
    const size_t len = strlen(name), data = rows * cols * 8u;
    const uint32_t head[] = {REB__MI_MATRIX, (uint32_t)(reb__mat5_overhead(name) + data),
                             REB__MI_UINT32, 8u, REB__MX_DOUBLE_CLASS, 0u,
                             REB__MI_INT32, 8u, (uint32_t)rows, (uint32_t)cols,
                             REB__MI_INT8, (uint32_t)len};
    static const char zeros[8] = {0};
    const uint32_t dtag[] = {REB__MI_DOUBLE, (uint32_t)data};
    if (reb__put_u32s(fp, head, sizeof head / sizeof head[0]) || fwrite(name, 1, len, fp) != len ||
        fwrite(zeros, 1, reb__pad8(len) - len, fp) != reb__pad8(len) - len || reb__put_u32s(fp, dtag, 2))
        return -1;
    return 0;
}

/* The 128-byte header and the prologue of `name` with 0 rows (patched in reb__mat5_finish). */
static int reb__mat5_start(reb_writer *w)
{
    char head[128];
    memset(head, ' ', 116);
    static const char text[] = "MATLAB 5.0 MAT-file, Created by: rebsim";
    memcpy(head, text, sizeof text - 1);
    memset(head + 116, 0, 8); /* no subsystem data */
    const uint16_t version = 0x0100u, endian = ('M' << 8) | 'I';
    memcpy(head + 124, &version, 2);
    memcpy(head + 126, &endian, 2);
    if (fwrite(head, 1, sizeof head, w->fp) != sizeof head || reb__mat5_begin(w->fp, w->name, 0, 1)) {
        char eb[128];
        return reb__error(REB_EIO, "cannot write '%s': %s", w->tmp, reb__strerror(errno, eb, sizeof eb));
    }
    return REB_OK;
}

/* Append the fs_hz scalar, then rewrite the prologue with the real number of rows. */
static int reb__mat5_finish(reb_writer *w)
{
    const double fs = w->fs_hz;
    int bad = reb__mat5_begin(w->fp, "fs_hz", 1, 1) || fwrite(&fs, sizeof fs, 1, w->fp) != 1 ||
              fseek(w->fp, 128, SEEK_SET) != 0 || reb__mat5_begin(w->fp, w->name, w->frames, 1) ||
              fseek(w->fp, 0, SEEK_END) != 0;
    if (bad) {
        char eb[128];
        return reb__error(REB_EIO, "cannot write '%s': %s", w->path, reb__strerror(errno, eb, sizeof eb));
    }
    return reb__close_stream(&w->fp, w->path);
}

int reb_writer_create(reb_writer **out, const char *path, reb_out_format f, const char *name, double fs_hz,
                      size_t n_channels)
{
    assert(out && path);
    *out = NULL;
    if (!name) name = "x";
    if ((unsigned)f > (unsigned)REB_OUT_MAT)
        return reb__error(REB_EINVAL, "unknown output format %d", (int)f);
    if (!(fs_hz > 0) || !isfinite(fs_hz))
        return reb__error(REB_EINVAL, "output '%s': sampling rate %g Hz must be finite and > 0", path, fs_hz);
    if (n_channels == 0) return reb__error(REB_EINVAL, "output '%s': no channels", path);
    if (f == REB_OUT_WAV && (fs_hz != floor(fs_hz) || fs_hz > INT_MAX))
        return reb__error(REB_EINVAL, "output '%s': WAV needs an integer sampling rate, not %.10g Hz", path,
                          fs_hz);
    if (f == REB_OUT_WAV && n_channels > 1024)
        return reb__error(REB_EINVAL, "output '%s': WAV holds at most 1024 channels, not %zu", path,
                          n_channels);
    if (f == REB_OUT_MAT && (!reb__valid_mat_name(name) || strcmp(name, "fs_hz") == 0))
        return reb__error(REB_EINVAL,
                          "output '%s': '%s' is not a usable MATLAB variable name (a letter, then letters, "
                          "digits or _, at most 63; not fs_hz)",
                          path, name);
    if (f == REB_OUT_CSV) {
        /* the header must read back as n_channels names: see reb_table_read */
        size_t commas = 0;
        for (const char *p = name; *p; p++)
            commas += *p == ',';
        char *end;
        double v = strtod(name, &end);
        (void)v;
        if (!*name || strpbrk(name, "\r\n\t#;\"") || (n_channels == 1 && strpbrk(name, " ")) ||
            (commas != 0 && commas != n_channels - 1) || *end == '\0')
            return reb__error(REB_EINVAL,
                              "output '%s': '%s' is not a usable CSV column name (not empty, not a number, "
                              "no line break, tab, #, ; or \"; commas only between one name per channel)",
                              path, name);
    }

    reb_writer *w = reb__calloc_array(1, sizeof *w);
    if (!w) return REB_ENOMEM;
    w->fmt = f;
    w->nch = n_channels;
    w->fs_hz = fs_hz;
    w->fd = -1;
    int rc = REB_ENOMEM;
    if (!(w->path = reb__strdup(path)) || !(w->name = reb__strdup(name))) goto fail;
    rc = reb__tmp_create(path, &w->tmp, &w->fd);
    if (rc) goto fail;
    switch (f) {
    case REB_OUT_WAV: {
        SF_INFO info;
        memset(&info, 0, sizeof info);
        info.samplerate = (int)fs_hz;
        info.channels = (int)n_channels;
        /* plain WAVE_FORMAT_IEEE_FLOAT, the most widely readable float WAV (limit: 4 GiB of data) */
        info.format = SF_FORMAT_WAV | SF_FORMAT_FLOAT;
        w->sf = sf_open_fd(w->fd, SFM_WRITE, &info, SF_FALSE);
        if (!w->sf) {
            rc = reb__error(REB_EINTERNAL, "libsndfile cannot start '%s': %s", path, sf_strerror(NULL));
            goto fail;
        }
        /* the PEAK chunk carries time(NULL): two runs would differ byte for byte */
        sf_command(w->sf, SFC_SET_ADD_PEAK_CHUNK, NULL, SF_FALSE);
        break;
    }
    case REB_OUT_MAT:
        if (n_channels > 1) {
            /* column-major needs every frame of channel 0 first: buffered, written by matio at
             * commit; the empty temporary only reserves the name */
            close(w->fd);
            w->fd = -1;
            break;
        }
        /* one channel streams like F32 */
        /* fall through */
    case REB_OUT_F32:
    case REB_OUT_CSV:
        w->fp = fdopen(w->fd, "wb");
        if (!w->fp) {
            char eb[128];
            rc = reb__error(REB_EIO, "cannot open '%s': %s", w->tmp, reb__strerror(errno, eb, sizeof eb));
            goto fail;
        }
        w->fd = -1; /* owned by fp now */
        if (f == REB_OUT_F32) {
            w->fbuf = reb__malloc_array(REB__F32_BLOCK, 4);
            if (!w->fbuf) {
                rc = REB_ENOMEM;
                goto fail;
            }
        } else if (f == REB_OUT_MAT) {
            if ((rc = reb__mat5_start(w)) != REB_OK) goto fail;
        } else if ((rc = reb__csv_header(w)) != REB_OK)
            goto fail;
        break;
    }
    *out = w;
    return REB_OK;
fail:
    reb_writer_destroy(w);
    return rc;
}

int reb_writer_write(reb_writer *w, const double *x, size_t n_frames)
{
    assert(w && (x || n_frames == 0));
    if (w->state != REB__W_OPEN)
        return reb__error(REB_EINVAL, "output '%s': write after commit or failure", w->path);
    if (n_frames > SIZE_MAX / w->nch) return reb__error(REB_ENOMEM, "output '%s': too many frames", w->path);
    const size_t nv = n_frames * w->nch;
    const size_t max_frames = reb_out_format_max_frames(w->fmt, w->nch);
    if (n_frames > max_frames - w->frames)
        return reb__fail(w, reb__error(REB_ERANGE,
                                       "output '%s': the %s format holds at most %zu frames of %zu channel(s) "
                                       "(32-bit sizes); use f32 or csv for longer signals",
                                       w->path, reb__out_names[w->fmt], max_frames, w->nch));
    const double lim = (w->fmt == REB_OUT_WAV || w->fmt == REB_OUT_F32) ? (double)FLT_MAX : DBL_MAX;
    for (size_t i = 0; i < nv; i++)
        if (!(fabs(x[i]) <= lim))
            return reb__error(REB_EINVAL, "output '%s': frame %zu channel %zu is %g%s", w->path,
                              w->frames + i / w->nch, i % w->nch, x[i],
                              isfinite(x[i]) ? ", beyond the float32 range" : "");
    switch (w->fmt) {
    case REB_OUT_WAV:
        errno = 0;
        if (sf_writef_double(w->sf, x, (sf_count_t)n_frames) != (sf_count_t)n_frames) {
            char eb[128];
            return reb__fail(w, reb__error(REB_EIO, "cannot write '%s': %s", w->path,
                                           reb__sf_reason(w->sf, errno, eb, sizeof eb)));
        }
        break;
    case REB_OUT_F32:
        for (size_t i = 0; i < nv;) {
            size_t k = nv - i < REB__F32_BLOCK ? nv - i : REB__F32_BLOCK;
            for (size_t j = 0; j < k; j++)
                reb__put_le_f32(w->fbuf + 4 * j, (float)x[i + j]);
            if (fwrite(w->fbuf, 4, k, w->fp) != k) {
                char eb[128];
                return reb__fail(w, reb__error(REB_EIO, "cannot write '%s': %s", w->path,
                                               reb__strerror(errno, eb, sizeof eb)));
            }
            i += k;
        }
        break;
    case REB_OUT_CSV: {
        /* shortest round-trip text, '.' whatever the locale (reb_format_double) */
        reb__csvbuf cb = {.fp = w->fp};
        for (size_t i = 0; i < nv && !cb.err; i++)
            reb__csv_put(&cb, x[i], (i + 1) % w->nch ? ',' : '\n');
        if (reb__csv_flush(&cb)) {
            char eb[128];
            return reb__fail(w, reb__error(REB_EIO, "cannot write '%s': %s", w->path,
                                           reb__strerror(cb.err, eb, sizeof eb)));
        }
        break;
    }
    case REB_OUT_MAT: {
        if (w->fp) {
            if (fwrite(x, sizeof *x, nv, w->fp) != nv) {
                char eb[128];
                return reb__fail(w, reb__error(REB_EIO, "cannot write '%s': %s", w->path,
                                               reb__strerror(errno, eb, sizeof eb)));
            }
            break;
        }
        size_t used = w->frames * w->nch;
        if (nv > w->cap - used) {
            size_t nc = w->cap ? w->cap : 4096;
            while (nc - used < nv) {
                if (nc > SIZE_MAX / 2) return reb__error(REB_ENOMEM, "output '%s': too large", w->path);
                nc *= 2;
            }
            double *b = reb__realloc_array(w->buf, nc, sizeof *b);
            if (!b) return REB_ENOMEM;
            w->buf = b;
            w->cap = nc;
        }
        memcpy(w->buf + used, x, nv * sizeof *x);
        break;
    }
    }
    w->frames += n_frames;
    /* large outputs: let the kernel write them out while the run goes on, not all at the commit */
    w->unsynced += nv * (w->fmt == REB_OUT_WAV || w->fmt == REB_OUT_F32 ? 4 : 8);
    if (w->unsynced >= REB__WRITEBACK_BYTES && (w->fd >= 0 || w->fp)) {
        reb__writeback_start(w->fd >= 0 ? w->fd : fileno(w->fp));
        w->unsynced = 0;
    }
    return REB_OK;
}

size_t reb_writer_frames(const reb_writer *w)
{
    assert(w);
    return w->frames;
}

static int reb__close_stream(FILE **fp, const char *path)
{
    char eb[128];
    int rc = REB_OK;
    if (fflush(*fp) != 0 || ferror(*fp))
        rc = reb__error(REB_EIO, "cannot write '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    else if (fsync(fileno(*fp)) != 0 && errno != EINVAL && errno != EROFS)
        rc = reb__error(REB_EIO, "cannot sync '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    if (fclose(*fp) != 0 && rc == REB_OK)
        rc = reb__error(REB_EIO, "cannot close '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    *fp = NULL;
    return rc;
}

/* Close the temporary with all data durable on disk; not yet renamed. */
static int reb__writer_finish(reb_writer *w)
{
    int rc = REB_OK;
    if (w->state == REB__W_FAILED) {
        reb__error(w->err_code, "%s", w->err_msg);
        return w->err_code;
    }
    if (w->state != REB__W_OPEN) return reb__error(REB_EINVAL, "output '%s': already committed", w->path);
    switch (w->fmt) {
    case REB_OUT_WAV: {
        errno = 0;
        int e = sf_close(w->sf), sys = errno;
        w->sf = NULL;
        if (e != 0) {
            char eb[128];
            rc = reb__error(REB_EIO, "cannot finish '%s': %s", w->path,
                            e == SF_ERR_SYSTEM && sys ? reb__strerror(sys, eb, sizeof eb) : sf_error_number(e));
        }
        int rs = reb__fsync_close(w->fd, w->path);
        w->fd = -1;
        if (rc == REB_OK) rc = rs;
        break;
    }
    case REB_OUT_F32:
    case REB_OUT_CSV:
        rc = reb__close_stream(&w->fp, w->path);
        break;
    case REB_OUT_MAT: {
        if (w->fp) {
            rc = reb__mat5_finish(w);
            break;
        }
        /* MATLAB arrays are column-major: one column per channel */
        double *cm = w->buf;
        if (w->nch > 1) {
            cm = reb__malloc_array(w->frames * w->nch, sizeof *cm);
            if (!cm) return reb__fail(w, REB_ENOMEM);
            for (size_t i = 0; i < w->frames; i++)
                for (size_t c = 0; c < w->nch; c++)
                    cm[c * w->frames + i] = w->buf[i * w->nch + c];
        }
        static const double none = 0;
        rc = reb__mat_write(w->tmp, w->name, cm ? cm : &none, w->frames, w->nch, w->fs_hz);
        if (cm != w->buf) free(cm);
        if (rc == REB_OK) rc = reb__fsync_path(w->tmp);
        break;
    }
    }
    if (rc) return reb__fail(w, rc);
    w->state = REB__W_FINISHED;
    return REB_OK;
}

static int reb__writer_publish(reb_writer *w)
{
    int rc = reb__publish(w->tmp, w->path);
    if (rc) return reb__fail(w, rc);
    w->state = REB__W_PUBLISHED;
    return REB_OK;
}

int reb_writer_commit(reb_writer *w)
{
    assert(w);
    if (w->in_set)
        return reb__error(REB_EINVAL, "output '%s' belongs to an output set: commit the set", w->path);
    int rc = reb__writer_finish(w);
    if (rc == REB_OK) rc = reb__writer_publish(w);
    if (rc && w->tmp) unlink(w->tmp);
    return rc;
}

void reb_writer_destroy(reb_writer *w)
{
    if (!w) return;
    if (w->sf) sf_close(w->sf);
    if (w->fp) fclose(w->fp);
    if (w->fd >= 0) close(w->fd);
    if (w->tmp && w->state != REB__W_PUBLISHED) unlink(w->tmp);
    free(w->tmp);
    free(w->path);
    free(w->name);
    free(w->buf);
    free(w->fbuf);
    free(w);
}

int reb_signal_write(const char *path, reb_out_format f, const char *name, const double *x, size_t n,
                     double fs_hz)
{
    reb_writer *w;
    int rc = reb_writer_create(&w, path, f, name, fs_hz, 1);
    if (rc) return rc;
    rc = reb_writer_write(w, x, n);
    if (rc == REB_OK) rc = reb_writer_commit(w);
    reb_writer_destroy(w);
    return rc;
}

/* ------------------------------------------------------------------------------------------------
 * Output sets
 * --------------------------------------------------------------------------------------------- */

typedef struct {
    char *filename, *path, *tmp; /* tmp: text entries only (writers keep their own) */
    reb_writer *w;               /* array entry, or NULL for text */
    FILE *fp;                    /* text stream still open, or NULL */
    int published;
    int by_name, pending; /* reb_outset_add_file: written by name; not yet reb_outset_file_done */
    int closed;           /* written and closed (by_name, reb_outset_add_bytes): fsynced by path at commit */
} reb__entry;

struct reb_outset {
    char *dir;
    int created_dir, committed, succeeded;
    int lock_fd; /* the folder's exclusive lock for the set's life */
    reb__entry *e;
    size_t n, cap;
};

int reb_outset_create(reb_outset **out, const char *dir)
{
    char eb[128];
    struct stat st;
    assert(out && dir);
    *out = NULL;
    if (!*dir) return reb__error(REB_EINVAL, "output folder name is empty");
    int created = 0;
    if (mkdir(dir, 0777) == 0)
        created = 1;
    else if (errno != EEXIST)
        return reb__error(REB_EIO, "cannot create output folder '%s': %s", dir,
                          reb__strerror(errno, eb, sizeof eb));
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode))
        return reb__error(REB_EIO, "output folder '%s' exists but is not a folder", dir);
    if (access(dir, W_OK | X_OK) != 0) {
        int e = errno;
        if (created) rmdir(dir);
        return reb__error(REB_EIO, "output folder '%s' is not writable: %s", dir,
                          reb__strerror(e, eb, sizeof eb));
    }
    /* one writer per folder: a second run into it is refused, not silently overwritten; under the
     * lock, temporaries of killed runs (dead owners) are removed */
    int lock_fd;
    int rc = reb__dir_lock(dir, 1, &lock_fd);
    if (rc) {
        if (created) rmdir(dir);
        return rc;
    }
    reb__tmp_sweep(dir);
    reb_outset *s = reb__calloc_array(1, sizeof *s);
    if (s) s->dir = reb__strdup(dir);
    if (!s || !s->dir) {
        free(s);
        reb__dir_unlock(lock_fd);
        if (created) rmdir(dir);
        return REB_ENOMEM;
    }
    s->created_dir = created;
    s->lock_fd = lock_fd;
    *out = s;
    return REB_OK;
}

const char *reb_outset_dir(const reb_outset *s)
{
    assert(s);
    return s->dir;
}

/* Check filename and append an entry holding its names; returns the entry via *e. */
static int reb__outset_entry(reb_outset *s, const char *filename, reb__entry **e)
{
    assert(s && filename);
    if (s->committed) return reb__error(REB_EINVAL, "output folder '%s': set already committed", s->dir);
    if (!*filename || strchr(filename, '/') || !strcmp(filename, ".") || !strcmp(filename, ".."))
        return reb__error(REB_EINVAL, "output file name '%s' must be a plain file name", filename);
    for (size_t i = 0; i < s->n; i++)
        if (strcmp(s->e[i].filename, filename) == 0)
            return reb__error(REB_EINVAL, "output file '%s' added twice to '%s'", filename, s->dir);
    if (s->n == s->cap) {
        size_t nc = s->cap ? 2 * s->cap : 8;
        reb__entry *ne = reb__realloc_array(s->e, nc, sizeof *ne);
        if (!ne) return REB_ENOMEM;
        s->e = ne;
        s->cap = nc;
    }
    reb__entry *x = &s->e[s->n];
    memset(x, 0, sizeof *x);
    size_t len = strlen(s->dir) + strlen(filename) + 2;
    x->filename = reb__strdup(filename);
    x->path = reb__malloc_array(len, 1);
    if (!x->filename || !x->path) {
        free(x->filename);
        free(x->path);
        return REB_ENOMEM;
    }
    snprintf(x->path, len, "%s/%s", s->dir, filename);
    s->n++;
    *e = x;
    return REB_OK;
}

static void reb__entry_drop_last(reb_outset *s)
{
    reb__entry *x = &s->e[--s->n];
    if (x->fp) fclose(x->fp);
    if (x->tmp) unlink(x->tmp);
    reb_writer_destroy(x->w);
    free(x->tmp);
    free(x->filename);
    free(x->path);
}

int reb_outset_add_writer(reb_outset *s, reb_writer **w, const char *filename, reb_out_format f,
                          const char *name, double fs_hz, size_t n_channels)
{
    reb__entry *x = NULL;
    assert(w);
    *w = NULL;
    int rc = reb__outset_entry(s, filename, &x);
    if (rc) return rc;
    rc = reb_writer_create(&x->w, x->path, f, name, fs_hz, n_channels);
    if (rc) {
        reb__entry_drop_last(s);
        return rc;
    }
    x->w->in_set = 1;
    *w = x->w;
    return REB_OK;
}

int reb_outset_add_bytes(reb_outset *s, const char *filename, const void *data, size_t n)
{
    reb__entry *x = NULL;
    int fd;
    assert(data || n == 0);
    int rc = reb__outset_entry(s, filename, &x);
    if (rc) return rc;
    rc = reb__tmp_create(x->path, &x->tmp, &fd);
    if (rc == REB_OK) {
        rc = n ? reb__write_all(fd, data, n, x->path) : REB_OK;
        if (rc == REB_OK) reb__writeback_start(fd);
        if (close(fd) != 0 && rc == REB_OK) {
            char eb[128];
            rc = reb__error(REB_EIO, "cannot close '%s': %s", x->path, reb__strerror(errno, eb, sizeof eb));
        }
    }
    if (rc) {
        reb__entry_drop_last(s);
        return rc;
    }
    /* made durable by the commit, with the others: one journal commit for all the set's small files
     * instead of one each */
    x->closed = 1;
    return REB_OK;
}

int reb_outset_add_text(reb_outset *s, const char *filename, const char *content)
{
    assert(content);
    return reb_outset_add_bytes(s, filename, content, strlen(content));
}

int reb_outset_add_text_stream(reb_outset *s, FILE **fp, const char *filename)
{
    reb__entry *x = NULL;
    int fd;
    assert(fp);
    *fp = NULL;
    int rc = reb__outset_entry(s, filename, &x);
    if (rc) return rc;
    rc = reb__tmp_create(x->path, &x->tmp, &fd);
    if (rc == REB_OK && !(x->fp = fdopen(fd, "w"))) {
        char eb[128];
        close(fd);
        rc = reb__error(REB_EIO, "cannot open '%s': %s", x->tmp, reb__strerror(errno, eb, sizeof eb));
    }
    if (rc) {
        reb__entry_drop_last(s);
        return rc;
    }
    *fp = x->fp;
    return REB_OK;
}

int reb_outset_add_file(reb_outset *s, const char *filename, const char **tmp_path)
{
    reb__entry *x = NULL;
    int fd;
    assert(tmp_path);
    *tmp_path = NULL;
    int rc = reb__outset_entry(s, filename, &x);
    if (rc == REB_OK && (rc = reb__tmp_create(x->path, &x->tmp, &fd)) == REB_OK) close(fd);
    if (rc) {
        if (x) reb__entry_drop_last(s);
        return rc;
    }
    x->by_name = x->pending = x->closed = 1;
    *tmp_path = x->tmp;
    return REB_OK;
}

int reb_outset_file_done(reb_outset *s, const char *filename)
{
    assert(s && filename);
    for (size_t i = 0; i < s->n; i++)
        if (s->e[i].by_name && strcmp(s->e[i].filename, filename) == 0) {
            s->e[i].pending = 0;
            reb__writeback_path(s->e[i].tmp);
            return REB_OK;
        }
    return reb__error(REB_EINVAL, "output folder '%s': no file '%s' added with reb_outset_add_file", s->dir,
                      filename);
}

/* Remove every temporary and every file already renamed (a failed commit leaves nothing). */
static void reb__outset_undo(reb_outset *s)
{
    for (size_t i = 0; i < s->n; i++) {
        reb__entry *x = &s->e[i];
        if (x->fp) {
            fclose(x->fp);
            x->fp = NULL;
        }
        if (x->published)
            unlink(x->path);
        else if (x->tmp)
            unlink(x->tmp);
        else if (x->w && x->w->state == REB__W_PUBLISHED)
            unlink(x->path);
        x->published = 0;
        if (x->w) {
            reb_writer_destroy(x->w); /* unlinks its temporary */
            x->w = NULL;
        }
        free(x->tmp);
        x->tmp = NULL;
    }
}

int reb_outset_commit(reb_outset *s)
{
    assert(s);
    if (s->committed) return reb__error(REB_EINVAL, "output folder '%s': set already committed", s->dir);
    int rc = REB_OK;
    /* phase 1: every file complete and durable under its temporary name */
    for (size_t i = 0; i < s->n && rc == REB_OK; i++) {
        reb__entry *x = &s->e[i];
        if (x->w)
            rc = reb__writer_finish(x->w);
        else if (x->fp)
            rc = reb__close_stream(&x->fp, x->path);
        else if (x->by_name && x->pending)
            rc = reb__error(REB_EINVAL, "output '%s' is not finished (reb_outset_file_done not called)", x->path);
        else if (x->closed)
            rc = reb__fsync_path(x->tmp);
    }
    /* phase 2: rename them all */
    for (size_t i = 0; i < s->n && rc == REB_OK; i++) {
        reb__entry *x = &s->e[i];
        if (x->w)
            rc = reb__writer_publish(x->w);
        else if ((rc = reb__publish(x->tmp, x->path)) == REB_OK)
            x->published = 1;
    }
    s->committed = 1;
    if (rc) {
        reb__outset_undo(s);
        return rc;
    }
    s->succeeded = 1;
    return REB_OK;
}

void reb_outset_destroy(reb_outset *s)
{
    if (!s) return;
    if (!s->succeeded) reb__outset_undo(s);
    for (size_t i = 0; i < s->n; i++) {
        reb__entry *x = &s->e[i];
        if (x->fp) fclose(x->fp);
        reb_writer_destroy(x->w);
        free(x->tmp);
        free(x->filename);
        free(x->path);
    }
    if (!s->succeeded && s->created_dir) rmdir(s->dir); /* only succeeds when empty */
    reb__dir_unlock(s->lock_fd);
    free(s->e);
    free(s->dir);
    free(s);
}
