/* Structural check of a MATLAB file before libmatio reads it (issue 14: crafted sub-1 KB files made
 * libmatio allocate gigabytes and run for minutes; truncated or size-lying files were read "OK"
 * with zeros in place of the missing samples).
 *
 * The whole file is walked, element by element, as the MathWorks "MAT-File Format" document
 * describes level 4 and level 5 files, before libmatio is given it:
 *  - every data element (tag + data + padding) lies inside its parent element, and the top-level
 *    elements inside the file; a size running past its parent or the end of the file is
 *    "truncated";
 *  - a compressed element (miCOMPRESSED) is inflated with zlib in a streaming pass (bounded
 *    memory): its compressed size lies in the file, the inflated element claims no more than zlib
 *    can make of those bytes (1032 : 1), the stream ends where the element says, and the inflated
 *    element is checked like an uncompressed one;
 *  - array flags, dimensions (>= 2, none negative, product without overflow) and name come in the
 *    documented order; a numeric array's real (and imaginary) part holds exactly numel values of
 *    its storage type; a cell array holds numel arrays, a struct numel x nfields, nested at most
 *    REB__MAT_DEPTH deep, each counted against the bytes that must hold it before anything is
 *    trusted; character data and sparse parts fit their element;
 *  - function handles and opaque objects (classes 16, 17) are refused: libmatio 1.5 reads their
 *    content as cells that Mat_VarFree never frees;
 *  - level 4: every record's header is valid (machine IEEE little or big endian, precision,
 *    type, name length) and its data fit the file; v4 sparse records (whose dimensions libmatio
 *    takes from the data) are refused;
 *  - v7.3 (HDF5): the HDF5 signature at byte 512; the content is left to libmatio and HDF5, with
 *    the allocation cap of reb__mat_alloc_cap applied by the reader.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <zlib.h>

#include "core/error_internal.h"
#include "io/io_internal.h"

#define REB__MAT_DEPTH 32             /* nesting of cells and structs */
#define REB__MAT_MAX_RANK 1024        /* dimensions of one array */
#define REB__ZLIB_MAX_RATIO 1032u     /* deflate cannot expand input more than this */
#define REB__MAT_MAX_NAMELEN 65536u   /* struct field name length */

enum {
    MI_INT8 = 1, MI_UINT8, MI_INT16, MI_UINT16, MI_INT32, MI_UINT32, MI_SINGLE, MI_DOUBLE = 9,
    MI_INT64 = 12, MI_UINT64, MI_MATRIX, MI_COMPRESSED, MI_UTF8, MI_UTF16, MI_UTF32
};

typedef struct {
    FILE *f;
    const char *path;
    int swap;             /* file byte order differs from the host's */
    uint64_t size;        /* file size */
    int z_on;             /* reads come from the inflated stream of a compressed element */
    z_stream z;
    uint64_t z_left;      /* compressed bytes of the element not yet given to zlib */
    int z_end;            /* the stream ended */
    unsigned char zin[16384];
    unsigned char scratch[16384];
    char var[80];         /* "variable 3 at byte 1234" for messages */
} reb__mv;

static int reb__mv_fail(reb__mv *v, const char *what)
{
    return reb__error(REB_EFORMAT, "%s: not a valid MAT file: %s: %s", v->path, v->var, what);
}

static uint32_t reb__mv_u32(const reb__mv *v, const unsigned char *p)
{
    uint32_t x = v->swap ? (uint32_t)p[3] | (uint32_t)p[2] << 8 | (uint32_t)p[1] << 16 | (uint32_t)p[0] << 24
                         : (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
    return x;
}

/* Give zlib the next compressed bytes of the element when it has used the last ones. */
static int reb__mv_refill(reb__mv *v)
{
    if (v->z.avail_in > 0 || v->z_left == 0) return REB_OK;
    size_t k = v->z_left < sizeof v->zin ? (size_t)v->z_left : sizeof v->zin;
    if (fread(v->zin, 1, k, v->f) != k) return reb__mv_fail(v, "truncated (inside compressed data)");
    v->z.next_in = v->zin;
    v->z.avail_in = (uInt)k;
    v->z_left -= k;
    return REB_OK;
}

/* One inflate step into z.next_out/avail_out: REB_OK (progress or the end), else the failure. */
static int reb__mv_inflate(reb__mv *v)
{
    int rc = reb__mv_refill(v);
    if (rc) return rc;
    int zr = inflate(&v->z, Z_NO_FLUSH);
    if (zr == Z_STREAM_END) {
        v->z_end = 1;
        return REB_OK;
    }
    if (zr == Z_OK) return REB_OK;
    if (zr == Z_BUF_ERROR && v->z.avail_in == 0 && v->z_left == 0) return reb__mv_fail(v, "truncated compressed data");
    return reb__mv_fail(v, "corrupt compressed data");
}

/* n bytes of the element: from the file, or inflated from the compressed element being read. The
 * host is taken to be little-endian for "no swap", as everywhere in the io module. */
static int reb__mv_read(reb__mv *v, void *dst, size_t n)
{
    if (!v->z_on) {
        if (fread(dst, 1, n, v->f) != n) return reb__mv_fail(v, "truncated (the file ends inside an element)");
        return REB_OK;
    }
    v->z.next_out = dst;
    v->z.avail_out = (uInt)n;
    while (v->z.avail_out > 0) {
        if (v->z_end) return reb__mv_fail(v, "compressed data end before the array they hold is complete");
        int rc = reb__mv_inflate(v);
        if (rc) return rc;
    }
    return REB_OK;
}

/* After the array of a compressed element: the stream ends, at most 7 bytes of padding later. */
static int reb__mv_z_finish(reb__mv *v)
{
    size_t extra = 0;
    while (!v->z_end) {
        unsigned char b[8];
        v->z.next_out = b;
        v->z.avail_out = sizeof b;
        int rc = reb__mv_inflate(v);
        if (rc) return rc;
        extra += sizeof b - v->z.avail_out;
        if (extra > 7) return reb__mv_fail(v, "compressed data hold bytes after the array");
    }
    return REB_OK;
}

static int reb__mv_skip(reb__mv *v, uint64_t n)
{
    if (!v->z_on) {
        /* the caller checked that n lies inside the file */
        if (n > 0 && fseeko(v->f, (off_t)n, SEEK_CUR) != 0) return reb__mv_fail(v, "cannot seek");
        return REB_OK;
    }
    while (n > 0) {
        size_t k = n < sizeof v->scratch ? (size_t)n : sizeof v->scratch;
        int rc = reb__mv_read(v, v->scratch, k);
        if (rc) return rc;
        n -= k;
    }
    return REB_OK;
}

/* A data element's tag from *budget bytes: type, byte count, and for the small element format
 * (data in the tag) the 4 data bytes. The tag and data with padding must fit *budget; they are
 * taken from it. The data itself is still to be read or skipped (normal format). */
typedef struct {
    uint32_t type, nbytes;
    int small;
    unsigned char sd[4];
    uint64_t pad;
} reb__tag;

static int reb__mv_tag(reb__mv *v, uint64_t *budget, reb__tag *t)
{
    unsigned char b[8];
    if (*budget < 8) return reb__mv_fail(v, "an element's tag runs past the element that holds it");
    int rc = reb__mv_read(v, b, 8);
    if (rc) return rc;
    *budget -= 8;
    uint32_t w = reb__mv_u32(v, b);
    memset(t, 0, sizeof *t);
    if (w >> 16) { /* small data element: type in the low, byte count in the high 16 bits */
        t->small = 1;
        t->type = w & 0xFFFFu;
        t->nbytes = w >> 16;
        if (t->nbytes > 4) return reb__mv_fail(v, "a small data element claims more than 4 bytes");
        memcpy(t->sd, b + 4, 4);
        return REB_OK;
    }
    t->type = w;
    t->nbytes = reb__mv_u32(v, b + 4);
    if ((uint64_t)t->nbytes > *budget) return reb__mv_fail(v, "truncated (an element claims more bytes than remain)");
    *budget -= t->nbytes;
    /* padding to 8 bytes; a writer that left out the last pad before the end is tolerated */
    uint64_t pad = (8u - t->nbytes % 8u) % 8u;
    t->pad = pad < *budget ? pad : *budget;
    *budget -= t->pad;
    return REB_OK;
}

/* Skip a normal element's data and padding (small elements have none). */
static int reb__mv_skip_data(reb__mv *v, const reb__tag *t)
{
    return t->small ? REB_OK : reb__mv_skip(v, (uint64_t)t->nbytes + t->pad);
}

/* Bytes per value of a numeric storage type, 0 if it is none. */
static uint32_t reb__mi_size(uint32_t type)
{
    switch (type) {
    case MI_INT8: case MI_UINT8: case MI_UTF8: return 1;
    case MI_INT16: case MI_UINT16: case MI_UTF16: return 2;
    case MI_INT32: case MI_UINT32: case MI_SINGLE: case MI_UTF32: return 4;
    case MI_DOUBLE: case MI_INT64: case MI_UINT64: return 8;
    default: return 0;
    }
}

static int reb__mi_numeric(uint32_t type)
{
    return type != MI_UTF8 && type != MI_UTF16 && type != MI_UTF32 && reb__mi_size(type) != 0;
}

/* A part holding exactly numel values of a numeric type (the real or imaginary part of an array). */
static int reb__mv_part(reb__mv *v, uint64_t *budget, uint64_t numel, const char *what)
{
    reb__tag t;
    int rc = reb__mv_tag(v, budget, &t);
    if (rc) return rc;
    if (!reb__mi_numeric(t.type)) {
        char m[96];
        snprintf(m, sizeof m, "the %s of a numeric array has storage type %u", what, t.type);
        return reb__mv_fail(v, m);
    }
    if ((uint64_t)t.nbytes != numel * reb__mi_size(t.type)) {
        char m[160];
        snprintf(m, sizeof m, "the %s holds %u bytes, the dimensions need %llu values of %u bytes (truncated or "
                 "size-lying data)", what, t.nbytes, (unsigned long long)numel, reb__mi_size(t.type));
        return reb__mv_fail(v, m);
    }
    return reb__mv_skip_data(v, &t);
}

/* A 4-byte int32 value in its own element (small or normal): the struct field name length. */
static int reb__mv_int32(reb__mv *v, uint64_t *budget, int32_t *out)
{
    reb__tag t;
    int rc = reb__mv_tag(v, budget, &t);
    if (rc) return rc;
    if (t.type != MI_INT32 || t.nbytes != 4) return reb__mv_fail(v, "a field name length is not one int32");
    unsigned char b[4];
    if (t.small)
        memcpy(b, t.sd, 4);
    else if ((rc = reb__mv_read(v, b, 4)) != REB_OK || (rc = reb__mv_skip(v, t.pad)) != REB_OK)
        return rc;
    uint32_t u = reb__mv_u32(v, b);
    memcpy(out, &u, sizeof *out);
    return REB_OK;
}

static int reb__mv_matrix(reb__mv *v, uint64_t n, int depth, int tail_slack);

/* count miMATRIX children, each at least a tag, from *budget. */
static int reb__mv_children(reb__mv *v, uint64_t *budget, uint64_t count, int depth)
{
    if (count > *budget / 8) return reb__mv_fail(v, "more cells or fields than the bytes that must hold them");
    for (uint64_t i = 0; i < count; i++) {
        reb__tag t;
        int rc = reb__mv_tag(v, budget, &t);
        if (rc) return rc;
        if (t.small || t.type != MI_MATRIX) return reb__mv_fail(v, "a cell or field is not an array element");
        if ((rc = reb__mv_matrix(v, t.nbytes, depth + 1, 0)) != REB_OK) return rc;
        if ((rc = reb__mv_skip(v, t.pad)) != REB_OK) return rc;
    }
    return REB_OK;
}

/* Field names of a struct or object: their length, then nfields names. */
static int reb__mv_fields(reb__mv *v, uint64_t *budget, uint64_t *nfields)
{
    int32_t len = 0;
    int rc = reb__mv_int32(v, budget, &len);
    if (rc) return rc;
    if (len < 1 || (uint32_t)len > REB__MAT_MAX_NAMELEN) return reb__mv_fail(v, "struct field name length out of range");
    reb__tag t;
    if ((rc = reb__mv_tag(v, budget, &t)) != REB_OK) return rc;
    if (t.type != MI_INT8 || t.nbytes % (uint32_t)len != 0)
        return reb__mv_fail(v, "struct field names are not a whole number of names");
    *nfields = t.nbytes / (uint32_t)len;
    return reb__mv_skip_data(v, &t);
}

/* The content of an miMATRIX element of n bytes. tail_slack: the element may claim up to 8 bytes
 * more than its parts hold (libmatio 1.5 writes compressed char arrays so); the caller checks that
 * nothing follows. */
static int reb__mv_matrix(reb__mv *v, uint64_t n, int depth, int tail_slack)
{
    if (n == 0) return REB_OK; /* an empty array (cells of nothing) */
    if (depth > REB__MAT_DEPTH) return reb__mv_fail(v, "cells or structs nested too deep");
    uint64_t budget = n;
    reb__tag t;
    unsigned char b[8];
    /* array flags: class, complex/logical bits; nzmax */
    int rc = reb__mv_tag(v, &budget, &t);
    if (rc) return rc;
    if (t.small || t.type != MI_UINT32 || t.nbytes != 8) return reb__mv_fail(v, "array flags missing");
    if ((rc = reb__mv_read(v, b, 8)) != REB_OK) return rc;
    const uint32_t flags = reb__mv_u32(v, b), cls = flags & 0xFFu;
    const int complex = (flags & 0x0800u) != 0;
    /* dimensions: rank >= 2 int32 values >= 0, product without overflow */
    if ((rc = reb__mv_tag(v, &budget, &t)) != REB_OK) return rc;
    if (t.type != MI_INT32 || t.nbytes % 4 != 0 || t.nbytes / 4 < 2 || t.nbytes / 4 > REB__MAT_MAX_RANK)
        return reb__mv_fail(v, "array dimensions missing or of a rank below 2");
    uint64_t numel = 1;
    for (uint32_t k = 0; k < t.nbytes / 4; k++) {
        if ((rc = reb__mv_read(v, b, 4)) != REB_OK) return rc;
        uint32_t u = reb__mv_u32(v, b);
        if (u > INT32_MAX) return reb__mv_fail(v, "a negative array dimension");
        if (u != 0 && numel > (UINT64_C(1) << 53) / u) return reb__mv_fail(v, "array dimensions too large to exist");
        numel *= u;
    }
    if ((rc = reb__mv_skip(v, t.pad)) != REB_OK) return rc;
    /* name */
    if ((rc = reb__mv_tag(v, &budget, &t)) != REB_OK) return rc;
    if (t.type != MI_INT8 && t.type != MI_UINT8 && t.type != MI_UTF8) return reb__mv_fail(v, "array name missing");
    if ((rc = reb__mv_skip_data(v, &t)) != REB_OK) return rc;
    uint64_t nfields = 0;
    switch (cls) {
    case 1: /* cell */
        rc = reb__mv_children(v, &budget, numel, depth);
        break;
    case 3: /* object: class name, then as a struct */
        if ((rc = reb__mv_tag(v, &budget, &t)) != REB_OK) return rc;
        if (t.type != MI_INT8) return reb__mv_fail(v, "object class name missing");
        if ((rc = reb__mv_skip_data(v, &t)) != REB_OK) return rc;
        /* fall through */
    case 2: /* struct */
        if ((rc = reb__mv_fields(v, &budget, &nfields)) != REB_OK) return rc;
        if (nfields != 0 && numel > UINT64_MAX / nfields) return reb__mv_fail(v, "struct too large to exist");
        rc = reb__mv_children(v, &budget, numel * nfields, depth);
        break;
    case 4: /* char */
        if ((rc = reb__mv_tag(v, &budget, &t)) != REB_OK) return rc;
        if (reb__mi_size(t.type) == 0) return reb__mv_fail(v, "character data of an unknown type");
        /* UTF-8 varies in length (1 to 4 bytes a character); the fixed-size types hold exactly numel */
        if (t.type == MI_UTF8 ? (uint64_t)t.nbytes > 4 * numel
                              : (uint64_t)t.nbytes != numel * reb__mi_size(t.type))
            return reb__mv_fail(v, "character data do not match the dimensions");
        rc = reb__mv_skip_data(v, &t);
        break;
    case 5: { /* sparse: row indices, column starts, values (and imaginary values) */
        uint64_t count[4] = {0, 0, 0, 0};
        for (int part = 0; part < (complex ? 4 : 3) && !rc; part++) {
            if ((rc = reb__mv_tag(v, &budget, &t)) != REB_OK) return rc;
            uint32_t sz = reb__mi_size(t.type);
            if ((part < 2 && t.type != MI_INT32) || (part >= 2 && !reb__mi_numeric(t.type)) || t.nbytes % sz != 0)
                return reb__mv_fail(v, "sparse array parts malformed");
            count[part] = t.nbytes / sz;
            rc = reb__mv_skip_data(v, &t);
        }
        if (!rc && (count[2] > count[0] || (complex && count[3] != count[2])))
            return reb__mv_fail(v, "sparse array has more values than row indices");
        break;
    }
    case 6: case 7: case 8: case 9: case 10: case 11: case 12: case 13: case 14: case 15: /* numeric */
        rc = reb__mv_part(v, &budget, numel, "real part");
        if (!rc && complex) rc = reb__mv_part(v, &budget, numel, "imaginary part");
        break;
    case 16: case 17:
        /* function handle, opaque object: libmatio 1.5 reads their content as cells and Mat_VarFree
         * does not free it (a leak on every such variable, found by the mat fuzz target), and what
         * is in them is not documented to be checked here: the file is refused */
        return reb__mv_fail(v, cls == 16 ? "a function handle (not read: only numeric, char, cell and struct "
                                           "arrays are)"
                                         : "an opaque object (not read: only numeric, char, cell and struct "
                                           "arrays are)");
    default: {
        char m[64];
        snprintf(m, sizeof m, "unknown array class %u", cls);
        return reb__mv_fail(v, m);
    }
    }
    if (rc) return rc;
    if (budget != 0 && !(tail_slack && budget <= 8)) return reb__mv_fail(v, "an array element holds bytes after its data");
    return REB_OK;
}

/* A compressed top-level element of n bytes: one array element inflated. */
static int reb__mv_compressed(reb__mv *v, uint64_t n)
{
    memset(&v->z, 0, sizeof v->z);
    if (inflateInit(&v->z) != Z_OK) return reb__error(REB_ENOMEM, "%s: zlib cannot start", v->path);
    v->z_on = 1;
    v->z_left = n;
    v->z_end = 0;
    uint64_t budget = UINT64_MAX;
    reb__tag t;
    int rc = reb__mv_tag(v, &budget, &t);
    if (!rc && (t.small || t.type != MI_MATRIX)) rc = reb__mv_fail(v, "compressed data do not hold an array");
    /* zlib cannot expand n bytes more than REB__ZLIB_MAX_RATIO times: a larger claim is a lie */
    if (!rc && (uint64_t)t.nbytes + 8 > REB__ZLIB_MAX_RATIO * n + 64) {
        char m[160];
        snprintf(m, sizeof m, "compressed array claims %u bytes, more than its %llu compressed bytes can hold",
                 t.nbytes, (unsigned long long)n);
        rc = reb__mv_fail(v, m);
    }
    if (!rc) rc = reb__mv_matrix(v, t.nbytes, 0, 1);
    if (!rc) rc = reb__mv_z_finish(v);
    inflateEnd(&v->z);
    v->z_on = 0;
    if (rc) return rc;
    /* unused compressed bytes (after the stream's end) are skipped like matio does */
    return reb__mv_skip(v, v->z_left);
}

static int reb__mv_level5(reb__mv *v)
{
    uint64_t pos = 128;
    if (fseeko(v->f, 128, SEEK_SET) != 0) return reb__mv_fail(v, "cannot seek");
    for (size_t k = 0; pos < v->size; k++) {
        snprintf(v->var, sizeof v->var, "variable %zu at byte %llu", k + 1, (unsigned long long)pos);
        uint64_t budget = v->size - pos;
        reb__tag t;
        int rc = reb__mv_tag(v, &budget, &t);
        if (rc) return rc;
        if (t.small) return reb__mv_fail(v, "a top-level element in the small format");
        if (t.type == MI_MATRIX)
            rc = reb__mv_matrix(v, t.nbytes, 0, 0);
        else if (t.type == MI_COMPRESSED)
            rc = reb__mv_compressed(v, t.nbytes);
        else {
            char m[80];
            snprintf(m, sizeof m, "a top-level element of type %u is not an array", t.type);
            return reb__mv_fail(v, m);
        }
        if (!rc && t.type == MI_MATRIX) rc = reb__mv_skip(v, t.pad);
        if (rc) return rc;
        pos += 8 + (uint64_t)t.nbytes + (t.type == MI_MATRIX ? t.pad : 0);
        if (fseeko(v->f, (off_t)pos, SEEK_SET) != 0) return reb__mv_fail(v, "cannot seek");
    }
    return REB_OK;
}

/* Level 4: records of a 20-byte header (type MOPT, rows, columns, imaginary flag, name length),
 * the name, then the data. */
static int reb__mv_level4(reb__mv *v)
{
    uint64_t pos = 0;
    if (v->size == 0) return reb__error(REB_ENODATA, "%s: empty file", v->path);
    for (size_t k = 0; pos < v->size; k++) {
        snprintf(v->var, sizeof v->var, "variable %zu at byte %llu", k + 1, (unsigned long long)pos);
        unsigned char h[20];
        if (v->size - pos < 20 || fseeko(v->f, (off_t)pos, SEEK_SET) != 0 || fread(h, 1, 20, v->f) != 20)
            return k ? reb__mv_fail(v, "truncated (a record header runs past the end of the file)")
                     : reb__error(REB_EFORMAT, "%s: not a MATLAB file (too short for any header)", v->path);
        /* the machine digit M of MOPT says the byte order: read little-endian, else big-endian */
        v->swap = 0;
        uint32_t mopt = reb__mv_u32(v, h);
        if (mopt > 9999) {
            v->swap = 1;
            mopt = reb__mv_u32(v, h);
        }
        const uint32_t m = mopt / 1000, o = mopt / 100 % 10, p = mopt / 10 % 10, ty = mopt % 10;
        const uint32_t rows = reb__mv_u32(v, h + 4), cols = reb__mv_u32(v, h + 8), imagf = reb__mv_u32(v, h + 12),
                       namlen = reb__mv_u32(v, h + 16);
        static const unsigned psize[6] = {8, 4, 4, 2, 2, 1};
        if (mopt > 9999 || m > 1 || o != 0 || p > 5 || ty > 2 || imagf > 1 || rows > INT32_MAX || cols > INT32_MAX)
            return k ? reb__mv_fail(v, "record header is not a MATLAB level 4 header")
                     : reb__error(REB_EFORMAT, "%s: not a MATLAB file (no level 5 header and no valid level 4 "
                                  "header)", v->path);
        if (ty == 2) return reb__mv_fail(v, "level 4 sparse matrices are not read (their size is taken from the data)");
        if (namlen < 1 || namlen > v->size - pos - 20) return reb__mv_fail(v, "name length runs past the end of the file");
        const uint64_t room = v->size - pos - 20 - namlen, cells = (uint64_t)rows * cols;
        if (cells > room || cells * psize[p] * (imagf ? 2u : 1u) > room)
            return reb__mv_fail(v, "truncated (the data run past the end of the file)");
        const uint64_t data = cells * psize[p] * (imagf ? 2u : 1u);
        pos += 20 + namlen + data;
    }
    return REB_OK;
}

int reb__mat_check(FILE *f, const char *path, reb__mat_file *info)
{
    char eb[128];
    struct stat st;
    memset(info, 0, sizeof *info);
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode))
        return reb__error(REB_EIO, "'%s' is not a regular file", path);
    reb__mv *v = reb__calloc_array(1, sizeof *v);
    if (!v) return REB_ENOMEM;
    v->f = f;
    v->path = path;
    v->size = (uint64_t)st.st_size;
    info->size = v->size;
    snprintf(v->var, sizeof v->var, "header");
    unsigned char h[128];
    int rc;
    rewind(f);
    int have_header = v->size >= 128 && fread(h, 1, 128, f) == 128;
    if (!have_header && ferror(f)) {
        rc = reb__error(REB_EIO, "cannot read '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
        goto done;
    }
    /* as libmatio decides: version 0x0100 (level 5) or 0x0200 (v7.3, HDF5) with a known endian mark */
    uint16_t version = (uint16_t)(h[124] | h[125] << 8), endian = (uint16_t)(h[126] | h[127] << 8);
    int swap = endian == 0x494D, known = endian == 0x4D49 || swap;
    if (swap) version = (uint16_t)(version >> 8 | version << 8);
    if (have_header && known && version == 0x0100) {
        v->swap = swap;
        info->version = 5;
        rc = reb__mv_level5(v);
    } else if (have_header && known && version == 0x0200) {
        static const unsigned char hdf5[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1A, '\n'};
        unsigned char sig[8];
        info->version = 73;
        rc = v->size >= 520 && fseeko(f, 512, SEEK_SET) == 0 && fread(sig, 1, 8, f) == 8 && !memcmp(sig, hdf5, 8)
                 ? REB_OK
                 : reb__error(REB_EFORMAT, "%s: not a valid MAT file: a v7.3 header without HDF5 data at byte 512",
                              path);
    } else {
        info->version = 4;
        rc = reb__mv_level4(v);
    }
done:
    free(v);
    rewind(f);
    return rc;
}

uint64_t reb__mat_alloc_cap(const reb__mat_file *info)
{
    /* What a file of this size can honestly hold once converted to doubles: a value is stored in
     * at least one byte (uint8 storage of a double array) and inflates at most 1032 : 1. */
    const uint64_t growth = 8u * REB__ZLIB_MAX_RATIO;
    return info->size > UINT64_MAX / growth ? UINT64_MAX : info->size * growth + 4096;
}
