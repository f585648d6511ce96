/* Result files of named arrays with units and axes: HDF5, MAT (libmatio), NPY, CSV (results.h).
 * Every file is a member of an output set (io.h: reb_outset_add_file), so it appears only when the
 * set is committed. Layouts in results.h and docs/io.md.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <jansson.h>
#include <math.h>
#include <matio.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/error_internal.h"
#include "core/h5_util.h"
#include "io/io_internal.h"
#include "io/results_internal.h"
#include "rebsim/results.h"

#define REB__NAME_MAX 63
#define REB__STEM_MAX 100
#define REB__PATH_MAX 900 /* group paths: room in the 1024-byte HDF5 path of a table */
/* MATLAB reads level-5 variables of at most 2^31 - 1 bytes; the struct's own tags, names and the
 * units take far less than this margin */
#define REB__MAT5_LIMIT ((size_t)INT32_MAX)
#define REB__MAT5_MARGIN ((size_t)1 << 16)
#define REB__MAT_HEADER "MATLAB 5.0 MAT-file, Created by: rebsim"
/* Datasets of at least this many bytes are aligned in results.h5 and written directly. */
#define REB__H5_DIRECT_MIN ((size_t)1 << 20)

static const char *const reb__fmt_names[] = {"h5", "mat", "npy", "csv"};

struct reb_results {
    reb_results_format fmt;
    reb_outset *set;
    char stem[REB__STEM_MAX + 1];
    int closed, failed, err_code;
    char err_msg[512];
    /* tables so far: "group\037name" keys and flat names */
    char **keys, **flats;
    size_t n_tables, cap_tables;
    /* files put into the set, '\n'-terminated names */
    char *files;
    size_t files_len, files_cap;
    json_t *attrs; /* attribute tree (MAT summary, NPY index; clash checks for every format) */
    json_t *index; /* NPY: the tables of <stem>_index.json */
    /* H5 */
    hid_t h5;
    reb__direct *dio; /* large datasets' bytes written directly (NULL: all through HDF5) */
    hid_t attr_g;     /* the group of the last attribute, kept open for the next (or H5I_INVALID_HID) */
    char attr_path[REB__PATH_MAX + 1];
    /* MAT */
    mat_t *mat;
    const char *mat_tmp; /* the set's temporary of <stem>.mat */
    char *mat73_tmp;     /* after turning into v7.3: the new file, renamed onto mat_tmp at close */
    size_t mat_limit;    /* bytes of one level-5 variable */
    char main_file[REB__STEM_MAX + 8];
};

/* ------------------------------------------------------------------------------------------------
 * names, errors
 * --------------------------------------------------------------------------------------------- */

int reb_results_format_parse(const char *name, reb_results_format *f)
{
    assert(name && f);
    for (int i = 0; i < 4; i++)
        if (reb__strcasecmp(name, reb__fmt_names[i]) == 0) {
            *f = (reb_results_format)i;
            return REB_OK;
        }
    if (reb__strcasecmp(name, "hdf5") == 0) {
        *f = REB_RESULTS_H5;
        return REB_OK;
    }
    return reb__error(REB_EINVAL, "unknown results format '%s' (h5, mat, npy, csv)", name);
}

const char *reb_results_format_name(reb_results_format f)
{
    return (unsigned)f <= (unsigned)REB_RESULTS_CSV ? reb__fmt_names[f] : NULL;
}

static int reb__is_letter(char c)
{
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z');
}

/* A name of len characters at s: letter, then letters/digits/_, at most 63. */
static int reb__name_ok(const char *s, size_t len)
{
    if (len == 0 || len > REB__NAME_MAX || !reb__is_letter(s[0])) return 0;
    for (size_t i = 1; i < len; i++)
        if (!reb__is_letter(s[i]) && !(s[i] >= '0' && s[i] <= '9') && s[i] != '_') return 0;
    return 1;
}

static int reb__name(const char *s)
{
    return s && reb__name_ok(s, strlen(s));
}

/* NULL, "" or names separated by single '/'. */
static int reb__path_ok(const char *p)
{
    if (!p || !*p) return 1;
    for (;;) {
        const char *slash = strchr(p, '/');
        size_t len = slash ? (size_t)(slash - p) : strlen(p);
        if (!reb__name_ok(p, len)) return 0;
        if (!slash) return 1;
        p = slash + 1;
    }
}

static int reb__text_ok(const char *s)
{
    for (; *s; s++)
        if ((unsigned char)*s < 0x20 || *s == 0x7f) return 0;
    return 1;
}

#define REB__NAME_RULE "a letter, then letters, digits or _, at most 63"

/* Record a failure: later calls replay it. */
static int reb__results_fail(reb_results *r, int rc)
{
    r->failed = 1;
    r->err_code = rc;
    snprintf(r->err_msg, sizeof r->err_msg, "%s", reb_last_error());
    return rc;
}

/* REB_OK when r may take another call, else the error. */
static int reb__results_usable(reb_results *r)
{
    if (r->failed) return reb__error(r->err_code, "%s", r->err_msg);
    if (r->closed) return reb__error(REB_EINVAL, "results '%s': already closed", r->main_file);
    return REB_OK;
}

static int reb__note_file(reb_results *r, const char *name)
{
    size_t len = strlen(name);
    if (r->files_len + len + 2 > r->files_cap) {
        size_t nc = r->files_cap ? 2 * r->files_cap : 256;
        while (nc < r->files_len + len + 2) nc *= 2;
        char *p = reb__realloc_array(r->files, nc, 1);
        if (!p) return REB_ENOMEM;
        r->files = p;
        r->files_cap = nc;
    }
    memcpy(r->files + r->files_len, name, len);
    r->files_len += len;
    r->files[r->files_len++] = '\n';
    r->files[r->files_len] = '\0';
    return REB_OK;
}

const char *reb_results_files(reb_results *r)
{
    assert(r);
    return r->files ? r->files : "";
}

/* Add filename to the set as a file written by name; *tmp its temporary. */
static int reb__results_file(reb_results *r, const char *filename, const char **tmp)
{
    int rc = reb_outset_add_file(r->set, filename, tmp);
    if (rc == REB_OK) rc = reb__note_file(r, filename);
    return rc;
}

/* The last component of group (or NULL). */
static const char *reb__group_leaf(const char *group)
{
    if (!group || !*group) return NULL;
    const char *s = strrchr(group, '/');
    return s ? s + 1 : group;
}

static void reb__flat_name(char *buf, size_t len, const reb_results_table *t)
{
    const char *leaf = reb__group_leaf(t->group);
    if (leaf)
        snprintf(buf, len, "%s_%s", t->name, leaf);
    else
        snprintf(buf, len, "%s", t->name);
}

/* ------------------------------------------------------------------------------------------------
 * H5
 * --------------------------------------------------------------------------------------------- */

/* Open the group at path (names separated by '/'; "" = root), creating what is missing. */
static hid_t reb__h5_group(hid_t file, const char *path)
{
    hid_t g = H5Gopen2(file, "/", H5P_DEFAULT);
    if (!path || !*path || reb__h5_bad(g < 0)) return g;
    char comp[REB__NAME_MAX + 1];
    for (const char *p = path;;) {
        const char *slash = strchr(p, '/');
        size_t len = slash ? (size_t)(slash - p) : strlen(p);
        memcpy(comp, p, len);
        comp[len] = '\0';
        htri_t ex = H5Lexists(g, comp, H5P_DEFAULT);
        hid_t next = H5I_INVALID_HID;
        if (ex > 0)
            next = H5Gopen2(g, comp, H5P_DEFAULT);
        else if (ex == 0) {
            hid_t gcpl = reb__h5_plist_no_times(H5P_GROUP_CREATE);
            if (gcpl >= 0) next = H5Gcreate2(g, comp, H5P_DEFAULT, gcpl, H5P_DEFAULT);
            if (gcpl >= 0) H5Pclose(gcpl);
        }
        reb__h5_bad(next < 0);
        H5Gclose(g);
        g = next;
        if (g < 0 || !slash) return g;
        p = slash + 1;
    }
}

/* A float64 dataset [n] named name in g from x, with the attribute unit: 0, -1 (HDF5 failed) or
 * the errno of a failed direct write (> 0). A large one (REB__H5_DIRECT_MIN bytes, when the
 * file takes direct writes and doubles are IEEE little-endian here) is a contiguous dataset
 * allocated at once, without fill values, at an offset aligned by the file's H5Pset_alignment; its
 * bytes are written there directly (reb__direct_pwrite), not through H5Dwrite and the page cache.
 * The file is the same HDF5 file for any reader. */
static int reb__h5_column(reb_results *r, hid_t g, const char *name, const char *unit, const double *x, size_t n)
{
    hsize_t dim = (hsize_t)n;
    int rc = -1;
    hid_t s = H5Screate_simple(1, &dim, NULL), dcpl = reb__h5_plist_no_times(H5P_DATASET_CREATE), d = -1;
    if (s < 0 || dcpl < 0) goto done;
    const int direct = r->dio && n >= REB__H5_DIRECT_MIN / sizeof *x &&
                       H5Tequal(H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE) > 0;
    if (direct && reb__h5_bad(H5Pset_layout(dcpl, H5D_CONTIGUOUS) < 0 ||
                              H5Pset_alloc_time(dcpl, H5D_ALLOC_TIME_EARLY) < 0 ||
                              H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER) < 0))
        goto done;
    d = H5Dcreate2(g, name, H5T_IEEE_F64LE, s, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (reb__h5_bad(d < 0)) goto done;
    haddr_t off = direct ? H5Dget_offset(d) : HADDR_UNDEF;
    if (off != HADDR_UNDEF && off <= (haddr_t)INT64_MAX) {
        if ((rc = reb__direct_pwrite(r->dio, x, n * sizeof *x, (off_t)off)) != 0) goto done;
    } else if (reb__h5_bad(n > 0 && H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x) < 0))
        goto done;
    rc = reb__h5_attr_string(d, "unit", unit);
done:
    if (d >= 0 && reb__h5_bad(H5Dclose(d) < 0)) rc = -1;
    if (dcpl >= 0) H5Pclose(dcpl);
    if (s >= 0) H5Sclose(s);
    return rc;
}

/* The file's descriptor (HDF5's sec2 driver, the default) handed to the kernel for writeback after
 * each table (reb__writeback_start): the large tables' pages are then written while the run goes
 * on, not all at the commit's fsync. */
static void reb__h5_writeback(reb_results *r)
{
    void *handle = NULL;
    hid_t fapl = H5Fget_access_plist(r->h5);
    if (fapl < 0) {
        H5Eclear2(H5E_DEFAULT);
        return;
    }
    if (H5Pget_driver(fapl) == H5FD_SEC2 && H5Fget_vfd_handle(r->h5, fapl, &handle) >= 0 && handle)
        reb__writeback_start(*(int *)handle);
    H5Pclose(fapl);
    H5Eclear2(H5E_DEFAULT);
}

static int reb__h5_table(reb_results *r, const reb_results_table *t)
{
    char path[1024], msg[400];
    if (t->group && *t->group)
        snprintf(path, sizeof path, "%s/%s", t->group, t->name);
    else
        snprintf(path, sizeof path, "%s", t->name);
    hid_t g = reb__h5_group(r->h5, path);
    int bad = g < 0;
    const char *names[64];
    const char **nm = t->n_columns <= 64 ? names : reb__malloc_array(t->n_columns, sizeof *nm);
    if (!nm) bad = 1;
    int sys = 0; /* a direct write failed: its errno */
    for (size_t c = 0; !bad && c < t->n_columns; c++) {
        nm[c] = t->columns[c].name;
        int cr = reb__h5_column(r, g, t->columns[c].name, t->columns[c].unit, t->columns[c].x, t->n);
        bad = cr != 0;
        sys = cr > 0 ? cr : 0;
    }
    if (!bad) bad = reb__h5_attr_strings(g, "columns", nm, t->n_columns) < 0;
    if (!bad && t->description) bad = reb__h5_attr_string(g, "description", t->description) < 0;
    if (!bad && t->axis_name) {
        bad = reb__h5_attr_string(g, "axis_name", t->axis_name) < 0 ||
              reb__h5_attr_string(g, "axis_unit", t->axis_unit) < 0;
        if (!bad && t->axis) {
            int cr = reb__h5_column(r, g, t->axis_name, t->axis_unit, t->axis, t->n);
            bad = cr != 0;
            sys = cr > 0 ? cr : 0;
        } else if (!bad)
            bad = reb__h5_attr_double(g, "axis_start", t->axis_start) < 0 ||
                  reb__h5_attr_double(g, "axis_step", t->axis_step) < 0;
    }
    if (nm != names) free(nm);
    if (g >= 0 && reb__h5_bad(H5Gclose(g) < 0)) bad = 1;
    if (sys) {
        char eb[128];
        return reb__error(REB_EIO, "cannot write table '%s' to '%s/%s': %s", path, reb_outset_dir(r->set),
                          r->main_file, reb__strerror(sys, eb, sizeof eb));
    }
    if (bad)
        return reb__error(REB_EIO, "cannot write table '%s' to '%s'%s", path, r->main_file,
                          reb__h5_message(msg, sizeof msg));
    return REB_OK;
}

/* ------------------------------------------------------------------------------------------------
 * MAT
 * --------------------------------------------------------------------------------------------- */

static matvar_t *reb__mat_doubles(const char *name, const double *x, size_t n)
{
    static const double none = 0;
    size_t dims[2] = {n, 1};
    return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, (void *)(uintptr_t)(n ? x : &none),
                         MAT_F_DONT_COPY_DATA);
}

static matvar_t *reb__mat_scalar(const char *name, const double *v)
{
    size_t dims[2] = {1, 1};
    return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, (void *)(uintptr_t)v, MAT_F_DONT_COPY_DATA);
}

static matvar_t *reb__mat_string(const char *name, const char *s)
{
    size_t dims[2] = {1, strlen(s)};
    return Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT8, 2, dims, (void *)(uintptr_t)s, MAT_F_DONT_COPY_DATA);
}

/* Set field `name` of the 1x1 struct st to v (v NULL: allocation failed). 0 or -1 (v freed). */
static int reb__mat_field(matvar_t *st, const char *name, matvar_t *v)
{
    if (!v) return -1;
    if (Mat_VarAddStructField(st, name) != 0 || Mat_VarSetStructFieldByName(st, name, 0, v) != NULL) {
        Mat_VarFree(v);
        return -1;
    }
    return 0;
}

static matvar_t *reb__mat_struct(const char *name)
{
    size_t dims[2] = {1, 1};
    return Mat_VarCreateStruct2(name, 2, dims, NULL);
}

/* Bytes of the level-5 variable of t (the columns, an explicit axis, and a margin for the rest). */
static size_t reb__mat_bytes(const reb_results_table *t)
{
    size_t arrays = t->n_columns + (t->axis_name && t->axis ? 1 : 0);
    if (t->n > (SIZE_MAX - REB__MAT5_MARGIN) / 8 / arrays) return SIZE_MAX;
    return t->n * 8 * arrays + REB__MAT5_MARGIN;
}

/* libmatio does not report failed writes of level-5 files (a full disk, a file size limit): walk
 * the variable tags of the closed file; they must tile it exactly and number n_vars. */
static int reb__mat5_verify(const reb_results *r, const char *path, size_t n_vars)
{
    char eb[128];
    FILE *f = fopen(path, "rb");
    if (!f) return reb__error(REB_EIO, "cannot reopen '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    unsigned char tag[8];
    off_t size = -1, off = 128;
    size_t count = 0;
    if (fseeko(f, 0, SEEK_END) == 0) size = ftello(f);
    while (size >= 0 && off + 8 <= size && fseeko(f, off, SEEK_SET) == 0 && fread(tag, 1, 8, f) == 8) {
        uint32_t nbytes; /* native byte order, as matio writes */
        memcpy(&nbytes, tag + 4, 4);
        off += 8 + (off_t)nbytes;
        count++;
    }
    fclose(f);
    if (off != size || count != n_vars)
        return reb__error(REB_EIO,
                          "cannot write '%s/%s': the file on disk is incomplete (%lld bytes, %zu of %zu variables; "
                          "disk full or a file size limit)",
                          reb_outset_dir(r->set), r->main_file, (long long)size, count, n_vars);
    return REB_OK;
}

/* Copy every variable of the level-5 temporary into a new v7.3 file, which takes the rest. */
static int reb__mat_to_73(reb_results *r)
{
    char msg[300];
    int rc = REB_OK;
    if (Mat_Close(r->mat) != 0) {
        r->mat = NULL;
        return reb__error(REB_EIO, "cannot close '%s'%s", r->main_file, reb__matio_take_message());
    }
    r->mat = NULL;
    if ((rc = reb__mat5_verify(r, r->mat_tmp, r->n_tables - 1)) != REB_OK) return rc;
    int fd;
    if ((rc = reb__tmp_create(r->mat_tmp, &r->mat73_tmp, &fd)) != REB_OK) return rc;
    close(fd);
    mat_t *dst = Mat_CreateVer(r->mat73_tmp, REB__MAT_HEADER, MAT_FT_MAT73);
    if (!dst)
        return reb__error(REB_ERANGE,
                          "'%s': a table beyond MATLAB's level-5 limit of 2^31 - 1 bytes per variable needs "
                          "MAT v7.3, which this libmatio cannot write%s",
                          r->main_file, reb__matio_take_message());
    mat_t *src = Mat_Open(r->mat_tmp, MAT_ACC_RDONLY);
    if (!src) rc = reb__error(REB_EIO, "cannot reopen '%s'%s", r->main_file, reb__matio_take_message());
    matvar_t *v;
    while (rc == REB_OK && src && (v = Mat_VarReadNext(src)) != NULL) {
        if (Mat_VarWrite(dst, v, MAT_COMPRESSION_NONE) != 0)
            rc = reb__error(REB_EIO, "cannot copy '%s' into the v7.3 file '%s'%s", v->name ? v->name : "?",
                            r->main_file, reb__matio_take_message());
        Mat_VarFree(v);
    }
    if (src) Mat_Close(src);
    r->mat = dst;
    (void)msg;
    return rc;
}

static int reb__mat_table(reb_results *r, const reb_results_table *t, const char *flat)
{
    int rc = REB_OK;
    if (reb__mat_bytes(t) > r->mat_limit && !r->mat73_tmp && (rc = reb__mat_to_73(r)) != REB_OK) return rc;
    matvar_t *st = reb__mat_struct(flat), *units = reb__mat_struct("units");
    int bad = !st || !units;
    for (size_t c = 0; !bad && c < t->n_columns; c++)
        bad = reb__mat_field(st, t->columns[c].name, reb__mat_doubles(t->columns[c].name, t->columns[c].x, t->n)) ||
              reb__mat_field(units, t->columns[c].name, reb__mat_string(t->columns[c].name, t->columns[c].unit));
    char f0[REB__NAME_MAX + 8], f1[REB__NAME_MAX + 8];
    if (!bad && t->axis_name) {
        if (t->axis)
            bad = reb__mat_field(st, t->axis_name, reb__mat_doubles(t->axis_name, t->axis, t->n));
        else {
            snprintf(f0, sizeof f0, "%s_start", t->axis_name);
            snprintf(f1, sizeof f1, "%s_step", t->axis_name);
            bad = reb__mat_field(st, f0, reb__mat_scalar(f0, &t->axis_start)) ||
                  reb__mat_field(st, f1, reb__mat_scalar(f1, &t->axis_step));
        }
        if (!bad) bad = reb__mat_field(units, t->axis_name, reb__mat_string(t->axis_name, t->axis_unit));
    }
    if (!bad) {
        bad = reb__mat_field(st, "units", units);
        units = NULL; /* owned by st now (or freed) */
    }
    if (!bad && t->description) bad = reb__mat_field(st, "description", reb__mat_string("description", t->description));
    if (bad)
        rc = reb__error(REB_EINTERNAL, "libmatio cannot build variable '%s'%s", flat, reb__matio_take_message());
    else if (Mat_VarWrite(r->mat, st, MAT_COMPRESSION_NONE) != 0)
        rc = reb__error(REB_EIO, "cannot write variable '%s' to '%s'%s", flat, r->main_file,
                        reb__matio_take_message());
    Mat_VarFree(units);
    Mat_VarFree(st);
    return rc;
}

/* A number of the attribute tree (see reb__attr). */
static double reb__attr_value(const json_t *v)
{
    if (json_is_real(v)) return json_real_value(v);
    json_int_t k = json_integer_value(v);
    return k == 0 ? NAN : k > 0 ? INFINITY : -INFINITY;
}

/* The attribute tree obj as a 1x1 struct named name (numbers: double scalars, strings: char);
 * NULL when libmatio fails. */
static matvar_t *reb__mat_from_json(const char *name, json_t *obj)
{
    matvar_t *st = reb__mat_struct(name);
    const char *key;
    json_t *v;
    json_object_foreach(obj, key, v)
    {
        matvar_t *f;
        size_t one[2] = {1, 1};
        double x;
        if (json_is_object(v))
            f = reb__mat_from_json(key, v);
        else if (json_is_string(v))
            f = reb__mat_string(key, json_string_value(v));
        else {
            x = reb__attr_value(v);
            f = Mat_VarCreate(key, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, one, &x, 0); /* copied */
        }
        if (!st || reb__mat_field(st, key, f)) {
            Mat_VarFree(st);
            return NULL;
        }
    }
    return st;
}

/* The attribute tree for JSON: non-finite numbers become null (in place, at close). */
static void reb__json_public(json_t *obj)
{
    const char *key;
    json_t *v;
    json_object_foreach(obj, key, v)
    {
        if (json_is_object(v))
            reb__json_public(v);
        else if (json_is_integer(v))
            json_object_set_new(obj, key, json_null());
    }
}

/* ------------------------------------------------------------------------------------------------
 * NPY, CSV
 * --------------------------------------------------------------------------------------------- */

static int reb__host_le(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b == 1;
}

/* Close fp (written to the temporary of filename); REB_EIO naming it on any stream error. */
static int reb__stream_done(reb_results *r, FILE *fp, const char *filename, int err)
{
    if (fflush(fp) != 0 && !err) err = errno ? errno : EIO;
    if (ferror(fp) && !err) err = EIO;
    if (fclose(fp) != 0 && !err) err = errno ? errno : EIO;
    if (err) {
        char eb[128];
        return reb__error(REB_EIO, "cannot write '%s/%s': %s", reb_outset_dir(r->set), filename,
                          reb__strerror(err, eb, sizeof eb));
    }
    return reb_outset_file_done(r->set, filename);
}

static FILE *reb__stream_open(reb_results *r, const char *filename, int *rc)
{
    const char *tmp;
    *rc = reb__results_file(r, filename, &tmp);
    if (*rc) return NULL;
    FILE *fp = fopen(tmp, "wb");
    if (!fp) {
        char eb[128];
        *rc = reb__error(REB_EIO, "cannot open '%s': %s", tmp, reb__strerror(errno, eb, sizeof eb));
    }
    return fp;
}

/* filename: a 1-D '<f8' .npy of the n values x. */
static int reb__npy_file(reb_results *r, const char *filename, const double *x, size_t n)
{
    int rc;
    FILE *fp = reb__stream_open(r, filename, &rc);
    if (!fp) return rc;
    char h[128];
    int len = snprintf(h + 10, sizeof h - 10, "{'descr': '<f8', 'fortran_order': False, 'shape': (%zu,), }", n);
    size_t total = 10 + (size_t)len + 1; /* + '\n' */
    size_t padded = (total + 63) / 64 * 64;
    memcpy(h, "\x93NUMPY\x01\x00", 8);
    const size_t hl = padded - 10;
    h[8] = (char)(hl & 0xff);
    h[9] = (char)(hl >> 8);
    memset(h + 10 + len, ' ', padded - total);
    h[padded - 1] = '\n';
    int err = fwrite(h, 1, padded, fp) != padded ? (errno ? errno : EIO) : 0;
    if (!err && n) {
        if (reb__host_le()) {
            if (fwrite(x, sizeof *x, n, fp) != n) err = errno ? errno : EIO;
        } else {
            unsigned char b[8 * 512];
            for (size_t i = 0; i < n && !err; i += 512) {
                size_t m = n - i < 512 ? n - i : 512;
                for (size_t j = 0; j < m; j++) {
                    unsigned char v[8];
                    memcpy(v, &x[i + j], 8);
                    for (int k = 0; k < 8; k++) b[8 * j + (size_t)k] = v[7 - k];
                }
                if (fwrite(b, 8, m, fp) != m) err = errno ? errno : EIO;
            }
        }
    }
    return reb__stream_done(r, fp, filename, err);
}

static int reb__npy_table(reb_results *r, const reb_results_table *t, const char *flat)
{
    char file[2 * REB__NAME_MAX + 16];
    json_t *jt = json_object(), *cols = json_array();
    int rc = jt && cols ? REB_OK : reb__error(REB_ENOMEM, "out of memory");
    if (rc == REB_OK) {
        json_object_set_new(jt, "group", json_string(t->group ? t->group : ""));
        json_object_set_new(jt, "name", json_string(t->name));
        json_object_set_new(jt, "flat_name", json_string(flat));
        if (t->description) json_object_set_new(jt, "description", json_string(t->description));
        json_object_set_new(jt, "rows", json_integer((json_int_t)t->n));
    }
    if (rc == REB_OK && t->axis_name) {
        json_t *ax = json_object();
        json_object_set_new(ax, "name", json_string(t->axis_name));
        json_object_set_new(ax, "unit", json_string(t->axis_unit));
        if (t->axis) {
            snprintf(file, sizeof file, "%s_%s.npy", flat, t->axis_name);
            rc = reb__npy_file(r, file, t->axis, t->n);
            json_object_set_new(ax, "file", json_string(file));
        } else {
            json_object_set_new(ax, "start", json_real(t->axis_start));
            json_object_set_new(ax, "step", json_real(t->axis_step));
        }
        json_object_set_new(jt, "axis", ax);
    }
    for (size_t c = 0; rc == REB_OK && c < t->n_columns; c++) {
        if (t->n_columns == 1)
            snprintf(file, sizeof file, "%s.npy", flat);
        else
            snprintf(file, sizeof file, "%s_%s.npy", flat, t->columns[c].name);
        rc = reb__npy_file(r, file, t->columns[c].x, t->n);
        json_t *jc = json_object();
        json_object_set_new(jc, "name", json_string(t->columns[c].name));
        json_object_set_new(jc, "unit", json_string(t->columns[c].unit));
        json_object_set_new(jc, "file", json_string(file));
        json_array_append_new(cols, jc);
    }
    if (rc == REB_OK) {
        json_object_set(jt, "columns", cols);
        json_array_append(r->index, jt);
    }
    json_decref(cols);
    json_decref(jt);
    return rc;
}

static int reb__csv_table(reb_results *r, const reb_results_table *t, const char *flat)
{
    char file[REB__NAME_MAX * 2 + 8];
    snprintf(file, sizeof file, "%s.csv", flat);
    int rc;
    FILE *fp = reb__stream_open(r, file, &rc);
    if (!fp) return rc;
    /* header: the names are plain (checked), so no quoting is needed */
    int err = 0;
    if (t->axis_name && fputs(t->axis_name, fp) == EOF) err = errno ? errno : EIO;
    for (size_t c = 0; !err && c < t->n_columns; c++)
        if (fprintf(fp, "%s%s", c || t->axis_name ? "," : "", t->columns[c].name) < 0) err = errno ? errno : EIO;
    if (!err && fputc('\n', fp) == EOF) err = errno ? errno : EIO;
    reb__csvbuf cb = {.fp = fp};
    const size_t last = t->n_columns - 1;
    for (size_t i = 0; !err && !cb.err && i < t->n; i++) {
        if (t->axis_name) reb__csv_put(&cb, t->axis ? t->axis[i] : t->axis_start + (double)i * t->axis_step, ',');
        for (size_t c = 0; c < t->n_columns; c++) reb__csv_put(&cb, t->columns[c].x[i], c == last ? '\n' : ',');
    }
    if (!err) err = reb__csv_flush(&cb);
    return reb__stream_done(r, fp, file, err);
}

/* ------------------------------------------------------------------------------------------------
 * the object
 * --------------------------------------------------------------------------------------------- */

int reb_results_create(reb_results **out, reb_outset *set, reb_results_format f, const char *stem)
{
    assert(out && set && stem);
    *out = NULL;
    if ((unsigned)f > (unsigned)REB_RESULTS_CSV) return reb__error(REB_EINVAL, "unknown results format %d", (int)f);
    size_t len = strlen(stem);
    int ok = len > 0 && len <= REB__STEM_MAX && stem[0] != '.';
    for (size_t i = 0; ok && i < len; i++)
        ok = reb__is_letter(stem[i]) || (stem[i] >= '0' && stem[i] <= '9') || strchr("_-.", stem[i]);
    if (!ok)
        return reb__error(REB_EINVAL,
                          "results name '%s' is not a plain name (letters, digits, _ - ., not starting with '.', "
                          "at most %d)",
                          stem, REB__STEM_MAX);
    reb_results *r = reb__calloc_array(1, sizeof *r);
    if (!r) return REB_ENOMEM;
    r->fmt = f;
    r->set = set;
    r->h5 = H5I_INVALID_HID;
    r->attr_g = H5I_INVALID_HID;
    r->mat_limit = REB__MAT5_LIMIT;
    memcpy(r->stem, stem, len + 1);
    snprintf(r->main_file, sizeof r->main_file, "%s%s", stem,
             f == REB_RESULTS_H5 ? ".h5" : f == REB_RESULTS_MAT ? ".mat" : f == REB_RESULTS_NPY ? "_index.json" : "");
    int rc = REB_OK;
    r->attrs = json_object();
    if (f == REB_RESULTS_NPY) r->index = json_array();
    if (!r->attrs || (f == REB_RESULTS_NPY && !r->index)) rc = reb__error(REB_ENOMEM, "out of memory");
    const char *tmp = NULL;
    if (rc == REB_OK && (f == REB_RESULTS_H5 || f == REB_RESULTS_MAT)) rc = reb__results_file(r, r->main_file, &tmp);
    if (rc == REB_OK && f == REB_RESULTS_H5) {
        char msg[400];
        reb__h5_quiet q;
        reb__h5_quiet_begin(&q);
        hid_t fcpl = reb__h5_plist_no_times(H5P_FILE_CREATE), fapl = H5Pcreate(H5P_FILE_ACCESS);
        /* large datasets on block boundaries, for the direct writes (reb__h5_column) */
        if (fcpl >= 0 && fapl >= 0 && H5Pset_alignment(fapl, REB__H5_DIRECT_MIN, REB__DIRECT_ALIGN) >= 0)
            r->h5 = H5Fcreate(tmp, H5F_ACC_TRUNC, fcpl, fapl);
        reb__h5_bad(r->h5 < 0);
        if (fcpl >= 0) H5Pclose(fcpl);
        if (fapl >= 0) H5Pclose(fapl);
        if (r->h5 < 0)
            rc = reb__error(REB_EINTERNAL, "HDF5 cannot create '%s'%s", tmp, reb__h5_message(msg, sizeof msg));
        reb__h5_quiet_end(&q);
        /* a file system without direct writes (some network ones): every dataset through HDF5 */
        if (rc == REB_OK) (void)reb__direct_create(&r->dio, tmp);
    } else if (rc == REB_OK && f == REB_RESULTS_MAT) {
        reb__matio_init();
        r->mat_tmp = tmp;
        /* a fixed header text: matio's default carries the date (two runs would differ) */
        r->mat = Mat_CreateVer(tmp, REB__MAT_HEADER, MAT_FT_MAT5); /* level 5: no HDF5 involved */
        if (!r->mat) rc = reb__error(REB_EINTERNAL, "libmatio cannot create '%s'%s", tmp, reb__matio_take_message());
    }
    if (rc) {
        reb_results_destroy(r);
        return rc;
    }
    *out = r;
    return REB_OK;
}

void reb__results_set_mat_limit(reb_results *r, size_t bytes)
{
    assert(r);
    r->mat_limit = bytes;
}

/* Every check of a table, before anything is written. */
static int reb__table_check(const reb_results *r, const reb_results_table *t, const char *flat)
{
    const char *tn = t->name ? t->name : "(null)";
    if (!reb__name(t->name)) return reb__error(REB_EINVAL, "table name '%s' is not a name (%s)", tn, REB__NAME_RULE);
    if (!reb__path_ok(t->group) || (t->group && strlen(t->group) > REB__PATH_MAX))
        return reb__error(REB_EINVAL, "table '%s': group '%s' is not a path of names (%s, separated by /, at most %d "
                          "characters)", tn, t->group, REB__NAME_RULE, REB__PATH_MAX);
    if (t->description && !reb__text_ok(t->description))
        return reb__error(REB_EINVAL, "table '%s': the description must be one line without control characters", tn);
    if (t->n_columns == 0 || !t->columns) return reb__error(REB_EINVAL, "table '%s' has no columns", tn);
    if (t->axis_name) {
        if (!reb__name(t->axis_name))
            return reb__error(REB_EINVAL, "table '%s': axis name '%s' is not a name (%s)", tn, t->axis_name,
                              REB__NAME_RULE);
        if (!t->axis_unit || !reb__text_ok(t->axis_unit))
            return reb__error(REB_EINVAL, "table '%s': axis '%s' needs a unit (one line)", tn, t->axis_name);
        if (!t->axis && !(isfinite(t->axis_start) && isfinite(t->axis_step)))
            return reb__error(REB_EINVAL, "table '%s': uniform axis '%s' start %g, step %g must be finite", tn,
                              t->axis_name, t->axis_start, t->axis_step);
    }
    for (size_t c = 0; c < t->n_columns; c++) {
        const reb_results_column *col = &t->columns[c];
        const char *cn = col->name ? col->name : "(null)";
        if (!reb__name(col->name))
            return reb__error(REB_EINVAL, "table '%s': column name '%s' is not a name (%s)", tn, cn, REB__NAME_RULE);
        if (!col->unit || !reb__text_ok(col->unit))
            return reb__error(REB_EINVAL, "table '%s': column '%s' needs a unit (one line; \"1\" if dimensionless)",
                              tn, cn);
        if (!col->x && t->n > 0) return reb__error(REB_EINVAL, "table '%s': column '%s' has no values", tn, cn);
        if (t->axis_name && strcmp(col->name, t->axis_name) == 0)
            return reb__error(REB_EINVAL, "table '%s': column '%s' has the axis's name", tn, cn);
        for (size_t d = 0; d < c; d++)
            if (strcmp(t->columns[d].name, col->name) == 0)
                return reb__error(REB_EINVAL, "table '%s': column '%s' appears twice", tn, cn);
        if (r->fmt == REB_RESULTS_MAT && (!strcmp(cn, "units") || !strcmp(cn, "description")))
            return reb__error(REB_EINVAL, "table '%s': a column may not be called '%s' in a MAT file (a field of the "
                              "struct)", tn, cn);
        if (r->fmt == REB_RESULTS_MAT && t->axis_name && !t->axis) {
            size_t al = strlen(t->axis_name);
            if (!strncmp(cn, t->axis_name, al) && (!strcmp(cn + al, "_start") || !strcmp(cn + al, "_step")))
                return reb__error(REB_EINVAL, "table '%s': column '%s' clashes with the uniform axis's field", tn, cn);
        }
    }
    if (t->axis_name && r->fmt == REB_RESULTS_MAT && !t->axis && strlen(t->axis_name) + 6 > REB__NAME_MAX)
        return reb__error(REB_EINVAL, "table '%s': axis name '%s' is too long for the MAT fields %s_start, _step", tn,
                          t->axis_name, t->axis_name);
    if (r->fmt == REB_RESULTS_MAT && (strlen(flat) > REB__NAME_MAX || !strcmp(flat, "summary")))
        return reb__error(REB_EINVAL, "table '%s': MAT variable name '%s' is %s", tn, flat,
                          strlen(flat) > REB__NAME_MAX ? "longer than 63 characters" : "taken by the attributes");
    /* duplicates */
    size_t gl = t->group ? strlen(t->group) : 0;
    for (size_t i = 0; i < r->n_tables; i++) {
        const char *k = r->keys[i], *sep = strchr(k, '\037');
        if ((size_t)(sep - k) == gl && (gl == 0 || !memcmp(k, t->group, gl)) && !strcmp(sep + 1, t->name))
            return reb__error(REB_EINVAL, "table '%s%s%s' added twice", gl ? t->group : "", gl ? "/" : "", tn);
        if (r->fmt != REB_RESULTS_H5 && !strcmp(r->flats[i], flat))
            return reb__error(REB_EINVAL, "table '%s%s%s': its %s name '%s' is taken by an earlier table", gl ? t->group : "",
                              gl ? "/" : "", tn, r->fmt == REB_RESULTS_MAT ? "variable" : "file", flat);
    }
    return REB_OK;
}

static int reb__remember(reb_results *r, const reb_results_table *t, const char *flat)
{
    if (r->n_tables == r->cap_tables) {
        size_t nc = r->cap_tables ? 2 * r->cap_tables : 16;
        char **k = reb__realloc_array(r->keys, nc, sizeof *k);
        if (!k) return REB_ENOMEM;
        r->keys = k;
        char **fl = reb__realloc_array(r->flats, nc, sizeof *fl);
        if (!fl) return REB_ENOMEM;
        r->flats = fl;
        r->cap_tables = nc;
    }
    size_t len = (t->group ? strlen(t->group) : 0) + strlen(t->name) + 2;
    char *k = reb__malloc_array(len, 1), *fl = reb__strdup(flat);
    if (!k || !fl) {
        free(k);
        free(fl);
        return REB_ENOMEM;
    }
    snprintf(k, len, "%s\037%s", t->group ? t->group : "", t->name);
    r->keys[r->n_tables] = k;
    r->flats[r->n_tables++] = fl;
    return REB_OK;
}

int reb_results_expect(reb_results *r, size_t column_bytes)
{
    assert(r);
    int rc = reb__results_usable(r);
    if (rc) return rc;
    if (r->dio && column_bytes >= REB__H5_DIRECT_MIN) reb__direct_prepare(r->dio);
    return REB_OK;
}

int reb_results_add_table(reb_results *r, const reb_results_table *t)
{
    assert(r && t);
    int rc = reb__results_usable(r);
    if (rc) return rc;
    char flat[2 * REB__NAME_MAX + 2];
    if (t->name) reb__flat_name(flat, sizeof flat, t);
    if ((rc = reb__table_check(r, t, t->name ? flat : "")) != REB_OK) return rc;
    if ((rc = reb__remember(r, t, flat)) != REB_OK) return rc;
    /* HDF5 quiet for MAT too: libmatio writes v7.3 through HDF5 */
    reb__h5_quiet q;
    reb__h5_quiet_begin(&q);
    reb__matio_init();
    switch (r->fmt) {
    case REB_RESULTS_H5:
        rc = reb__h5_table(r, t);
        if (rc == REB_OK) reb__h5_writeback(r);
        break;
    case REB_RESULTS_MAT: rc = reb__mat_table(r, t, flat); break;
    case REB_RESULTS_NPY: rc = reb__npy_table(r, t, flat); break;
    case REB_RESULTS_CSV: rc = reb__csv_table(r, t, flat); break;
    }
    reb__h5_quiet_end(&q);
    return rc ? reb__results_fail(r, rc) : REB_OK;
}

/* The JSON object of path in the attribute tree (created); NULL with REB_EINVAL when a component
 * is already a value. */
static json_t *reb__attr_node(reb_results *r, const char *path, int *rc)
{
    json_t *o = r->attrs;
    char comp[REB__NAME_MAX + 1];
    *rc = REB_OK;
    for (const char *p = path; p && *p;) {
        const char *slash = strchr(p, '/');
        size_t len = slash ? (size_t)(slash - p) : strlen(p);
        memcpy(comp, p, len);
        comp[len] = '\0';
        json_t *n = json_object_get(o, comp);
        if (n && !json_is_object(n)) {
            *rc = reb__error(REB_EINVAL, "attribute group '%s': '%s' is already an attribute there", path, comp);
            return NULL;
        }
        if (!n) {
            n = json_object();
            if (!n || json_object_set_new(o, comp, n) != 0) {
                *rc = reb__error(REB_ENOMEM, "out of memory");
                return NULL;
            }
        }
        o = n;
        p = slash ? slash + 1 : NULL;
    }
    return o;
}

/* Closes the kept attribute group; -1 when HDF5 failed to. */
static int reb__attr_group_close(reb_results *r)
{
    if (r->attr_g < 0) return 0;
    const int bad = reb__h5_bad(H5Gclose(r->attr_g) < 0);
    r->attr_g = H5I_INVALID_HID;
    return bad ? -1 : 0;
}

/* Set key of path to the number *num or the string str (exactly one given). */
static int reb__attr(reb_results *r, const char *path, const char *key, const double *num, const char *str)
{
    assert(r);
    int rc = reb__results_usable(r);
    if (rc) return rc;
    if (!path) path = "";
    if (!reb__path_ok(path) || strlen(path) > REB__PATH_MAX)
        return reb__error(REB_EINVAL, "attribute path '%s' is not a path of names (%s, separated by /, at most %d "
                          "characters)", path, REB__NAME_RULE, REB__PATH_MAX);
    if (!reb__name(key))
        return reb__error(REB_EINVAL, "attribute key '%s' is not a name (%s)", key ? key : "(null)", REB__NAME_RULE);
    if (str && !reb__text_ok(str))
        return reb__error(REB_EINVAL, "attribute '%s': the string must be one line without control characters", key);
    json_t *node = reb__attr_node(r, path, &rc);
    if (!node) return rc;
    json_t *old = json_object_get(node, key);
    if (old && json_is_object(old))
        return reb__error(REB_EINVAL, "attribute '%s' of '%s': a group of attributes has that name", key, path);
    /* numbers are reals in the tree; a non-finite one is the integer 0 (NaN), 1 (+Inf) or -1 (-Inf) */
    json_t *v = str ? json_string(str)
                    : isfinite(*num) ? json_real(*num) : json_integer(isnan(*num) ? 0 : *num > 0 ? 1 : -1);
    if (!v || json_object_set_new(node, key, v) != 0) return reb__error(REB_ENOMEM, "out of memory");
    if (r->fmt != REB_RESULTS_H5) return REB_OK;
    char msg[400];
    reb__h5_quiet q;
    reb__h5_quiet_begin(&q);
    /* a summary sets many attributes of one group in a row: its group stays open between them
     * (opening "marker_sets/shaft/fault_orders/h1" is a lookup per component) */
    if (r->attr_g >= 0 && strcmp(r->attr_path, path) != 0) reb__attr_group_close(r);
    if (r->attr_g < 0 && (r->attr_g = reb__h5_group(r->h5, path)) >= 0) snprintf(r->attr_path, sizeof r->attr_path, "%s", path);
    const hid_t g = r->attr_g;
    int bad = g < 0 || (str ? reb__h5_attr_string(g, key, str) : reb__h5_attr_double(g, key, *num)) < 0;
    if (bad) (void)reb__attr_group_close(r); /* reopened by the next attribute */
    /* not a failure of the object: the file stays consistent (a full disk shows at close) */
    if (bad)
        rc = reb__error(REB_EINTERNAL, "cannot write attribute '%s' of '/%s' to '%s'%s", key, path, r->main_file,
                        reb__h5_message(msg, sizeof msg));
    reb__h5_quiet_end(&q);
    return rc;
}

int reb_results_attr_number(reb_results *r, const char *path, const char *key, double v)
{
    return reb__attr(r, path, key, &v, NULL);
}

int reb_results_attr_string(reb_results *r, const char *path, const char *key, const char *v)
{
    assert(v);
    return reb__attr(r, path, key, NULL, v);
}

int reb_results_close(reb_results *r)
{
    assert(r);
    int rc = reb__results_usable(r);
    if (rc) return rc;
    r->closed = 1;
    char msg[400];
    switch (r->fmt) {
    case REB_RESULTS_H5: {
        reb__h5_quiet q;
        reb__h5_quiet_begin(&q);
        /* the direct writes finished before HDF5 closes (and sets the file's size) */
        int de = reb__direct_drain(r->dio);
        int ge = reb__attr_group_close(r);
        herr_t e = H5Fclose(r->h5);
        reb__h5_bad(e < 0);
        r->h5 = H5I_INVALID_HID;
        int dc = reb__direct_destroy(r->dio);
        r->dio = NULL;
        if (!de) de = dc;
        if (e < 0 || ge < 0) {
            rc = reb__error(REB_EIO, "cannot finish '%s'%s", r->main_file, reb__h5_message(msg, sizeof msg));
        } else if (de != 0) {
            char eb[128];
            rc = reb__error(REB_EIO, "cannot write '%s/%s': %s", reb_outset_dir(r->set), r->main_file,
                            reb__strerror(de, eb, sizeof eb));
        }
        reb__h5_quiet_end(&q);
        break;
    }
    case REB_RESULTS_MAT: {
        reb__h5_quiet q;
        reb__h5_quiet_begin(&q);
        reb__matio_init();
        if (json_object_size(r->attrs) > 0) {
            matvar_t *sum = reb__mat_from_json("summary", r->attrs);
            if (!sum)
                rc = reb__error(REB_EINTERNAL, "libmatio cannot build the summary variable%s", reb__matio_take_message());
            else if (Mat_VarWrite(r->mat, sum, MAT_COMPRESSION_NONE) != 0)
                rc = reb__error(REB_EIO, "cannot write variable 'summary' to '%s'%s", r->main_file,
                                reb__matio_take_message());
            Mat_VarFree(sum);
        }
        if (Mat_Close(r->mat) != 0 && rc == REB_OK)
            rc = reb__error(REB_EIO, "cannot finish '%s'%s", r->main_file, reb__matio_take_message());
        r->mat = NULL;
        if (rc == REB_OK && !r->mat73_tmp)
            rc = reb__mat5_verify(r, r->mat_tmp, r->n_tables + (json_object_size(r->attrs) > 0));
        if (rc == REB_OK && r->mat73_tmp) {
            if (rename(r->mat73_tmp, r->mat_tmp) != 0) {
                char eb[128];
                rc = reb__error(REB_EIO, "cannot rename '%s' to '%s': %s", r->mat73_tmp, r->mat_tmp,
                                reb__strerror(errno, eb, sizeof eb));
            } else {
                free(r->mat73_tmp);
                r->mat73_tmp = NULL;
            }
        }
        reb__h5_quiet_end(&q);
        break;
    }
    case REB_RESULTS_NPY: {
        json_t *doc = json_object();
        reb__json_public(r->attrs);
        char *text = NULL;
        if (doc) {
            json_object_set_new(doc, "format", json_string("rebsim results (NumPy .npy, one file per column)"));
            json_object_set_new(doc, "version", json_integer(1));
            json_object_set(doc, "tables", r->index);
            json_object_set(doc, "attributes", r->attrs);
            text = json_dumps(doc, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17));
        }
        size_t len = text ? strlen(text) : 0;
        char *withnl = text ? reb__malloc_array(len + 2, 1) : NULL;
        if (withnl) {
            memcpy(withnl, text, len);
            memcpy(withnl + len, "\n", 2);
        }
        rc = withnl ? reb_outset_add_text(r->set, r->main_file, withnl) : reb__error(REB_ENOMEM, "out of memory");
        if (rc == REB_OK) rc = reb__note_file(r, r->main_file);
        free(withnl);
        free(text);
        json_decref(doc);
        return rc ? reb__results_fail(r, rc) : REB_OK;
    }
    case REB_RESULTS_CSV: return REB_OK;
    }
    if (rc == REB_OK) rc = reb_outset_file_done(r->set, r->main_file);
    return rc ? reb__results_fail(r, rc) : REB_OK;
}

void reb_results_destroy(reb_results *r)
{
    if (!r) return;
    (void)reb__direct_destroy(r->dio);
    if (r->h5 >= 0) {
        reb__h5_quiet q;
        reb__h5_quiet_begin(&q);
        (void)reb__attr_group_close(r);
        H5Fclose(r->h5);
        H5Eclear2(H5E_DEFAULT);
        reb__h5_quiet_end(&q);
    }
    if (r->mat) {
        reb__h5_quiet q;
        reb__h5_quiet_begin(&q);
        Mat_Close(r->mat);
        reb__h5_quiet_end(&q);
    }
    if (r->mat73_tmp) {
        unlink(r->mat73_tmp);
        free(r->mat73_tmp);
    }
    for (size_t i = 0; i < r->n_tables; i++) {
        free(r->keys[i]);
        free(r->flats[i]);
    }
    free(r->keys);
    free(r->flats);
    free(r->files);
    json_decref(r->attrs);
    json_decref(r->index);
    free(r);
}
