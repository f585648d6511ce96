/* MATLAB .mat files through libmatio: reading a real numeric array, writing a v5 file.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <matio.h>

#include "core/error_internal.h"
#include "io/io_internal.h"

/* matio logs to stderr by default; the library never prints, so its messages are kept here and
 * appended to our error message instead. */
static _Thread_local char reb__matio_msg[256];
static pthread_once_t reb__matio_once = PTHREAD_ONCE_INIT;

static void reb__matio_log(int level, char *message)
{
    (void)level;
    snprintf(reb__matio_msg, sizeof reb__matio_msg, "%s", message ? message : "");
}

static void reb__matio_install(void)
{
    Mat_LogInitFunc("rebsim", reb__matio_log);
}

void reb__matio_init(void)
{
    pthread_once(&reb__matio_once, reb__matio_install);
    reb__matio_msg[0] = '\0';
}

const char *reb__matio_take_message(void)
{
    static _Thread_local char copy[sizeof reb__matio_msg + 2];
    if (reb__matio_msg[0])
        snprintf(copy, sizeof copy, ": %s", reb__matio_msg);
    else
        copy[0] = '\0';
    reb__matio_msg[0] = '\0';
    return copy;
}

static int reb__is_numeric(enum matio_classes c)
{
    return c >= MAT_C_DOUBLE && c <= MAT_C_UINT64;
}

/* Product of the dimensions; *overflow set (and SIZE_MAX returned) when it does not fit. */
static size_t reb__numel(const matvar_t *v, int *overflow)
{
    size_t n = 1;
    for (int i = 0; i < v->rank && v->dims; i++) {
        if (v->dims[i] != 0 && n > SIZE_MAX / v->dims[i]) {
            *overflow = 1;
            return SIZE_MAX;
        }
        n *= v->dims[i];
    }
    return n;
}

static int reb__is_fs_name(const char *name)
{
    return reb__strcasecmp(name, "fs") == 0 || reb__strcasecmp(name, "fs_hz") == 0;
}

static const char *reb__class_name(enum matio_classes c)
{
    switch (c) {
    case MAT_C_CELL:
        return "a cell array";
    case MAT_C_STRUCT:
        return "a struct";
    case MAT_C_OBJECT:
        return "an object";
    case MAT_C_CHAR:
        return "a char array";
    case MAT_C_SPARSE:
        return "a sparse matrix";
    case MAT_C_FUNCTION:
        return "a function handle";
    case MAT_C_EMPTY:
        return "empty";
    default:
        return "not a numeric array";
    }
}

/* Element i of a numeric matvar as double. */
static double reb__mat_elem(const matvar_t *v, size_t i)
{
    const void *d = v->data;
    switch (v->class_type) {
    case MAT_C_DOUBLE:
        return ((const double *)d)[i];
    case MAT_C_SINGLE:
        return (double)((const float *)d)[i];
    case MAT_C_INT8:
        return (double)((const int8_t *)d)[i];
    case MAT_C_UINT8:
        return (double)((const uint8_t *)d)[i];
    case MAT_C_INT16:
        return (double)((const int16_t *)d)[i];
    case MAT_C_UINT16:
        return (double)((const uint16_t *)d)[i];
    case MAT_C_INT32:
        return (double)((const int32_t *)d)[i];
    case MAT_C_UINT32:
        return (double)((const uint32_t *)d)[i];
    case MAT_C_INT64:
        return (double)((const int64_t *)d)[i];
    case MAT_C_UINT64:
        return (double)((const uint64_t *)d)[i];
    default:
        return NAN;
    }
}

static void reb__append_name(char *list, size_t len, size_t *count, const char *name)
{
    size_t used = strlen(list);
    if (*count < 8)
        snprintf(list + used, len - used, "%s%s", *count ? ", " : "", name);
    else if (*count == 8)
        snprintf(list + used, len - used, ", ...");
    (*count)++;
}

int reb__read_mat(const char *path, const reb_read_options *opt, double **x, size_t *n, double *fs_hz,
                  reb__read_info *ri)
{
    char all[256] = "", vectors[256] = "", fs_name[64] = "", only[64] = "";
    size_t n_all = 0, n_vec = 0;
    matvar_t *v = NULL;
    double *y = NULL;
    int rc = REB_OK;
    char eb[128];
    /* The file's structure is checked before libmatio sees it (mat_check.c), and libmatio is then
     * given the very file checked (its descriptor), not whatever the name points to by then. */
    FILE *f = fopen(path, "rb");
    if (!f) return reb__error(REB_EIO, "cannot open '%s': %s", path, reb__strerror(errno, eb, sizeof eb));
    reb__mat_file mf;
    if ((rc = reb__mat_check(f, path, &mf)) != REB_OK) {
        fclose(f);
        return rc;
    }
    char fd_path[64];
    snprintf(fd_path, sizeof fd_path, "/proc/self/fd/%d", fileno(f));
    const uint64_t cap = reb__mat_alloc_cap(&mf);
    reb__matio_init();
    mat_t *mat = Mat_Open(access(fd_path, R_OK) == 0 ? fd_path : path, MAT_ACC_RDONLY);
    if (!mat) {
        fclose(f);
        return reb__error(REB_EFORMAT, "%s: not a MATLAB file libmatio can read%s", path, reb__matio_take_message());
    }

    /* one pass over the headers: the names (for messages), the candidates, an fs scalar, and what
     * the chosen variable is, so that only a real numeric array within the cap is ever read */
    Mat_Rewind(mat);
    matvar_t *info;
    enum matio_classes t_class = MAT_C_EMPTY;
    int t_found = 0, t_complex = 0;
    size_t t_numel = 0;
    int t_overflow = 0;
    while ((info = Mat_VarReadNextInfo(mat)) != NULL) {
        const char *nm = info->name ? info->name : "?";
        reb__append_name(all, sizeof all, &n_all, nm);
        int numeric = reb__is_numeric(info->class_type) && !info->isComplex;
        int overflow = 0;
        size_t ne = reb__numel(info, &overflow);
        if (numeric && ne == 1 && !overflow && reb__is_fs_name(nm) && !fs_name[0])
            snprintf(fs_name, sizeof fs_name, "%s", nm);
        else if (numeric && info->rank == 2 && ne > 1) {
            if (n_vec == 0) snprintf(only, sizeof only, "%s", nm);
            reb__append_name(vectors, sizeof vectors, &n_vec, nm);
        }
        const char *want = opt->variable ? opt->variable : (n_vec == 1 ? only : NULL);
        if (!t_found && want && info->name && strcmp(info->name, want) == 0) {
            t_found = 1;
            t_class = info->class_type;
            t_complex = info->isComplex;
            t_numel = ne;
            t_overflow = overflow;
        }
        Mat_VarFree(info);
    }
    const char *target = opt->variable;
    if (!target) {
        if (n_vec == 0) {
            rc = reb__error(REB_ENODATA, "%s: no real numeric array in the file (variables: %s)", path,
                            n_all ? all : "none");
            goto done;
        }
        if (n_vec > 1) {
            rc = reb__error(REB_EINVAL, "%s: several arrays (%s): choose one by name with reb_read_options.variable", path, vectors);
            goto done;
        }
        target = only;
    }
    if (!t_found) {
        rc = reb__error(REB_ENODATA, "%s: no variable '%s' (variables: %s)", path, target, n_all ? all : "none");
        goto done;
    }
    if (!reb__is_numeric(t_class) || t_complex) {
        rc = reb__error(REB_EFORMAT, "%s: variable '%s' is %s, not a real numeric array", path, target,
                        t_complex ? "complex" : reb__class_name(t_class));
        goto done;
    }
    if (t_overflow || t_numel > cap / sizeof(double)) {
        rc = reb__error(REB_EFORMAT,
                        "%s: variable '%s' claims %zu%s values, more than a file of %llu bytes can hold (truncated or "
                        "size-lying file)",
                        path, target, t_numel, t_overflow ? "+" : "", (unsigned long long)mf.size);
        goto done;
    }
    v = Mat_VarRead(mat, target);
    if (!v) {
        rc = reb__error(REB_ENODATA, "%s: no variable '%s' (variables: %s)", path, target,
                        n_all ? all : "none");
        goto done;
    }
    if (!reb__is_numeric(v->class_type) || v->isComplex) {
        rc = reb__error(REB_EFORMAT, "%s: variable '%s' is %s, not a real numeric array", path, target,
                        v->isComplex ? "complex" : reb__class_name(v->class_type));
        goto done;
    }
    if (!v->data && t_numel > 0) {
        rc = reb__error(REB_EFORMAT, "%s: the data of variable '%s' cannot be read%s", path, target,
                        reb__matio_take_message());
        goto done;
    }
    if (v->rank != 2) {
        rc = reb__error(REB_EFORMAT, "%s: variable '%s' has %d dimensions, expected a vector or matrix", path,
                        target, v->rank);
        goto done;
    }
    /* what was read must be what the header pass announced (the reading and the check agree) */
    int ovf = 0;
    if (reb__numel(v, &ovf) != t_numel || ovf) {
        rc = reb__error(REB_EFORMAT, "%s: variable '%s' changed size between two reads of the file", path, target);
        goto done;
    }
    /* a vector in either orientation is one channel; an r x c matrix holds c channels of r samples */
    size_t rows = v->dims[0], cols = v->dims[1], total, nch;
    if (rows == 1 || cols == 1) {
        total = rows * cols;
        nch = 1;
    } else {
        total = rows;
        nch = cols;
    }
    if (total == 0) {
        rc = reb__error(REB_ENODATA, "%s: variable '%s' is empty", path, target);
        goto done;
    }
    if (opt->channel >= nch) {
        rc = reb__error(REB_ERANGE, "%s: column %zu of '%s' requested but it has %zu (0-based)", path,
                        opt->channel, target, nch);
        goto done;
    }
    double file_fs = 0;
    if (fs_name[0]) {
        matvar_t *fv = Mat_VarRead(mat, fs_name);
        int fs_ovf = 0;
        if (fv && fv->data && reb__numel(fv, &fs_ovf) == 1 && reb__is_numeric(fv->class_type) && !fv->isComplex)
            file_fs = reb__mat_elem(fv, 0);
        Mat_VarFree(fv);
        if (!(file_fs > 0) || !isfinite(file_fs)) {
            rc = reb__error(REB_EFORMAT, "%s: variable '%s' = %g is not a sampling rate", path, fs_name,
                            file_fs);
            goto done;
        }
    }
    size_t i0, cnt;
    rc = reb__region(path, opt, file_fs, total, fs_hz, &i0, &cnt, &y);
    if (rc) goto done;
    const size_t base = opt->channel * total + i0; /* column-major */
    for (size_t i = 0; i < cnt; i++)
        y[i] = reb__mat_elem(v, base + i);
    *x = y;
    *n = cnt;
    ri->first = i0;
    ri->channels = nch;
    y = NULL;
done:
    free(y);
    Mat_VarFree(v);
    Mat_Close(mat);
    fclose(f);
    return rc;
}

int reb__mat_write(const char *path, const char *name, const double *colmajor, size_t n_rows, size_t n_cols,
                   double fs_hz)
{
    reb__matio_init();
    /* a fixed header text: matio's default carries the creation date, which would make two runs
     * differ byte for byte */
    mat_t *mat = Mat_CreateVer(path, "MATLAB 5.0 MAT-file, Created by: rebsim", MAT_FT_MAT5);
    if (!mat) return reb__error(REB_EIO, "cannot create MAT file '%s'%s", path, reb__matio_take_message());
    int rc = REB_OK;
    size_t dims[2] = {n_rows, n_cols}, one[2] = {1, 1};
    double fs = fs_hz;
    matvar_t *v = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, (void *)(uintptr_t)colmajor,
                                MAT_F_DONT_COPY_DATA);
    matvar_t *f = Mat_VarCreate("fs_hz", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, one, &fs, MAT_F_DONT_COPY_DATA);
    if (!v || !f)
        rc = reb__error(REB_EINTERNAL, "libmatio cannot create variable '%s'%s", name,
                        reb__matio_take_message());
    else if (Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE) != 0 ||
             Mat_VarWrite(mat, f, MAT_COMPRESSION_NONE) != 0)
        rc = reb__error(REB_EIO, "cannot write MAT file '%s'%s", path, reb__matio_take_message());
    Mat_VarFree(v);
    Mat_VarFree(f);
    if (Mat_Close(mat) != 0 && rc == REB_OK)
        rc = reb__error(REB_EIO, "cannot close MAT file '%s'%s", path, reb__matio_take_message());
    return rc;
}
