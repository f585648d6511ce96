/* Dataset: HDF5 chunk files (write, read), manifest and verification. Layout in docs/dataset.md.
 * Every HDF5 call happens on the caller's thread: the serial HDF5 library is not thread-safe, so
 * reb_dataset_run calls these from its one writer thread only.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include <zlib.h>

#include "core/error_internal.h"
#include "dataset/dataset_internal.h"
#include "dataset/h5_internal.h"
#include "io/io_internal.h"
#include "rebsim/error.h"
#include "rebsim/io.h"
#include "rebsim/pulse.h"

#define FORMAT_VERSION 1
#define SIG_CHUNK ((hsize_t)1 << 18) /* samples per HDF5 chunk along a signal (1 MiB) */
#define IMP_CHUNK ((hsize_t)4096)
#define DEFLATE_LEVEL 4

static hid_t str_type(size_t n)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, n);
    H5Tset_strpad(t, H5T_STR_NULLTERM);
    return t;
}

hid_t reb__ds_row_type(void)
{
    hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(reb__ds_row));
    hid_t s32 = str_type(32), s16 = str_type(16);
#define U64(f) H5Tinsert(t, #f, HOFFSET(reb__ds_row, f), H5T_NATIVE_UINT64)
#define I32(f) H5Tinsert(t, #f, HOFFSET(reb__ds_row, f), H5T_NATIVE_INT32)
#define F64(f) H5Tinsert(t, #f, HOFFSET(reb__ds_row, f), H5T_NATIVE_DOUBLE)
    U64(example);
    I32(class_index);
    H5Tinsert(t, "class", HOFFSET(reb__ds_row, class_name), s32);
    H5Tinsert(t, "fault", HOFFSET(reb__ds_row, fault), s16);
    U64(seed);
    U64(checksum);
    U64(n_samples);
    U64(offset);
    U64(n_impacts);
    U64(impact_offset);
    F64(fs_hz);
    F64(duration_s);
    H5Tinsert(t, "speed", HOFFSET(reb__ds_row, speed), s16);
    F64(shaft_hz);
    F64(fm_amp_hz);
    F64(fm_rate_hz);
    F64(fm_phase_rad);
    F64(end_hz);
    F64(random_spread_hz);
    F64(random_bw_hz);
    F64(order);
    F64(jitter);
    F64(start_phase);
    F64(snr_db);
    F64(severity);
    F64(amp_scatter);
    F64(load_zone_depth);
    I32(pulse);
    H5Tinsert(t, "pulse_mode", HOFFSET(reb__ds_row, pulse_mode), s16);
    H5Tinsert(t, "amp_mode", HOFFSET(reb__ds_row, amp_mode), s16);
    F64(background_gain);
    U64(background_offset);
#undef U64
#undef I32
#undef F64
    H5Tclose(s32);
    H5Tclose(s16);
    return t;
}

hid_t reb__ds_impact_type(void)
{
    hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(reb__ds_impact_row));
    H5Tinsert(t, "example", HOFFSET(reb__ds_impact_row, example), H5T_NATIVE_UINT64);
    H5Tinsert(t, "index", HOFFSET(reb__ds_impact_row, index), H5T_NATIVE_UINT64);
    H5Tinsert(t, "t_s", HOFFSET(reb__ds_impact_row, t_s), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "start", HOFFSET(reb__ds_impact_row, start), H5T_NATIVE_UINT64);
    H5Tinsert(t, "period_s", HOFFSET(reb__ds_impact_row, period_s), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "shaft_hz", HOFFSET(reb__ds_impact_row, shaft_hz), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "amplitude", HOFFSET(reb__ds_impact_row, amplitude), H5T_NATIVE_DOUBLE);
    return t;
}

void reb__ds_row_from(reb__ds_row *r, const reb_dataset_spec *spec, const reb_ds_example *ex,
                      uint64_t offset, uint64_t impact_offset)
{
    const reb_ds_params *p = &ex->p;
    memset(r, 0, sizeof *r);
    r->example = p->example;
    r->class_index = (int32_t)p->class_index;
    snprintf(r->class_name, sizeof r->class_name, "%s", spec->classes[p->class_index].name);
    snprintf(r->fault, sizeof r->fault, "%s", reb__ds_fault_name(p->fault));
    r->seed = p->seed;
    r->checksum = ex->checksum;
    r->n_samples = ex->n_samples;
    r->offset = offset;
    r->n_impacts = ex->n_impacts;
    r->impact_offset = impact_offset;
    r->fs_hz = p->fs_hz;
    r->duration_s = p->duration_s;
    snprintf(r->speed, sizeof r->speed, "%s", reb__ds_speed_name(p->speed_kind));
    r->shaft_hz = p->shaft_hz;
    r->fm_amp_hz = p->fm_amp_hz;
    r->fm_rate_hz = p->fm_rate_hz;
    r->fm_phase_rad = p->fm_phase_rad;
    r->end_hz = p->end_hz;
    r->random_spread_hz = p->random_spread_hz;
    r->random_bw_hz = p->random_bw_hz;
    r->order = p->order;
    r->jitter = p->jitter;
    r->start_phase = p->start_phase;
    r->snr_db = p->snr_db;
    r->severity = p->severity;
    r->amp_scatter = p->amp_scatter;
    r->load_zone_depth = p->load_zone_depth;
    r->pulse = (int32_t)p->pulse_index;
    snprintf(r->pulse_mode, sizeof r->pulse_mode, "%s", reb__ds_pulse_mode_name(p->pulse_mode));
    snprintf(r->amp_mode, sizeof r->amp_mode, "%s", reb__ds_amp_mode_name(p->amp_mode));
    r->background_gain = p->background_gain;
    r->background_offset = p->background_offset;
}

const char *reb_dataset_manifest_header(void)
{
    return "example,class,fault,seed,file,row,n_samples,fs_hz,duration_s,speed,shaft_hz,fm_amp_hz,"
           "fm_rate_hz,fm_phase_rad,end_hz,random_spread_hz,random_bw_hz,order,jitter,start_phase,"
           "snr_db,severity,amp_scatter,load_zone_depth,pulse,pulse_mode,amp_mode,background_gain,background_offset,n_impacts,checksum";
}

int reb_dataset_manifest_row(char *buf, size_t len, const reb_dataset_spec *spec, const reb_ds_params *p,
                             const char *file, size_t row, size_t n_impacts, uint64_t checksum)
{
    /* the numbers as the shortest text that reads back to the same double (io.h) */
    const double d[18] = {p->fs_hz, p->duration_s, p->shaft_hz, p->fm_amp_hz, p->fm_rate_hz, p->fm_phase_rad,
                          p->end_hz, p->random_spread_hz, p->random_bw_hz, p->order, p->jitter, p->start_phase,
                          p->snr_db, p->severity, p->amp_scatter, p->load_zone_depth, p->background_gain, 0};
    char v[18][REB_FORMAT_DOUBLE_MAX];
    for (int i = 0; i < 17; i++) reb_format_double(d[i], v[i]);
    int k = snprintf(buf, len,
                     "%llu,%s,%s,%llu,%s,%zu,%zu,%s,%s,%s,%s,%s,%s,%s,%s,%s,"
                     "%s,%s,%s,%s,%s,%s,%s,%s,%zu,%s,%s,%s,%zu,%zu,%016llx",
                     (unsigned long long)p->example, spec->classes[p->class_index].name,
                     reb__ds_fault_name(p->fault), (unsigned long long)p->seed, file, row, p->n_samples, v[0],
                     v[1], reb__ds_speed_name(p->speed_kind), v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9],
                     v[10], v[11], v[12], v[13], v[14], v[15], p->pulse_index, reb__ds_pulse_mode_name(p->pulse_mode),
                     reb__ds_amp_mode_name(p->amp_mode), v[16], p->background_offset, n_impacts,
                     (unsigned long long)checksum);
    if (k < 0 || (size_t)k >= len) return reb__error(REB_ERANGE, "manifest row longer than %zu", len);
    return k;
}

/* ---------------------------------------------------------------------------------------------
 * Atomic file creation: HDF5 writes by name, so the file is created under a temporary name in the
 * destination folder, closed, fsync'ed and renamed.
 * ------------------------------------------------------------------------------------------ */

static int fsync_path(const char *path, int dir)
{
    int fd = open(path, dir ? O_RDONLY : O_RDWR);
    if (fd < 0) return reb__error(REB_EIO, "cannot open '%s' to sync: %s", path, strerror(errno));
    int rc = fsync(fd);
    close(fd);
    if (rc != 0 && !dir) return reb__error(REB_EIO, "cannot sync '%s': %s", path, strerror(errno));
    return REB_OK;
}

void reb__ds_tmp_name(char *buf, size_t len, const char *dir, const char *name)
{
    /* One process writes a given file once (chunks belong to one shard), so the pid suffices. */
    /* the io module's form ".<name>.tmp-<pid>-XXXXXX" (a fixed suffix here), so that the sweep of
     * dead owners' temporaries knows it */
    snprintf(buf, len, "%s/.%s.tmp-%ld-hdf5ds", dir, name, (long)getpid());
}

/* The shared lock, tried for up to 2 s: another shard may hold the exclusive one for the few
 * milliseconds of its sweep (a run that keeps it, an output set of another command, is refused). */
static int ds_lock_shared(const char *dir, int *fd)
{
    int rc = REB_OK;
    for (int k = 0; k < 40; k++) {
        if ((rc = reb__dir_lock(dir, 0, fd)) == REB_OK) return REB_OK;
        struct timespec ts = {0, 50000000L};
        nanosleep(&ts, NULL);
    }
    return rc;
}

int reb__ds_lock(const char *dir, int exclusive, int *fd)
{
    int rc = reb__dir_lock(dir, 1, fd);
    if (rc == REB_OK) {
        reb__tmp_sweep(dir); /* alone in the folder: leftovers of dead runs can go */
        if (!exclusive && flock(*fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK) {
            reb__dir_unlock(*fd);
            *fd = -1;
            return ds_lock_shared(dir, fd);
        }
        return REB_OK;
    }
    return exclusive ? rc : ds_lock_shared(dir, fd);
}

int reb__ds_publish(const char *tmp, const char *dir, const char *name)
{
    char final_path[4096];
    snprintf(final_path, sizeof final_path, "%s/%s", dir, name);
    int rc = fsync_path(tmp, 0);
    if (!rc && rename(tmp, final_path) != 0)
        rc = reb__error(REB_EIO, "cannot rename '%s' to '%s': %s", tmp, final_path, strerror(errno));
    if (!rc) fsync_path(dir, 1);
    if (rc) unlink(tmp);
    return rc;
}

static int h5err(const char *what, const char *path)
{
    return reb__error(REB_EIO, "HDF5: cannot %s in '%s'", what, path);
}

static int attr_u64(hid_t loc, const char *name, uint64_t v)
{
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(loc, name, H5T_STD_U64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t e = a < 0 ? -1 : H5Awrite(a, H5T_NATIVE_UINT64, &v);
    if (a >= 0) H5Aclose(a);
    H5Sclose(sp);
    return e < 0 ? -1 : 0;
}

static int attr_str(hid_t loc, const char *name, const char *v)
{
    hid_t t = str_type(strlen(v) + 1);
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(loc, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t e = a < 0 ? -1 : H5Awrite(a, t, v);
    if (a >= 0) H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
    return e < 0 ? -1 : 0;
}

static int read_attr_u64(hid_t loc, const char *name, uint64_t *v)
{
    if (H5Aexists(loc, name) <= 0) return -1;
    hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
    if (a < 0) return -1;
    herr_t e = H5Aread(a, H5T_NATIVE_UINT64, v);
    H5Aclose(a);
    return e < 0 ? -1 : 0;
}

/* A chunked, shuffled and deflated dataset; no timestamps, so files are reproducible bytewise. */
hid_t reb__ds_make_dataset(hid_t file, const char *name, hid_t type, int rank, const hsize_t *dims,
                          const hsize_t *chunk, int unlimited)
{
    hsize_t maxdims[2] = {dims[0], rank > 1 ? dims[1] : 0};
    if (unlimited) maxdims[0] = H5S_UNLIMITED;
    hid_t sp = H5Screate_simple(rank, dims, maxdims);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(dcpl, 0);
    H5Pset_chunk(dcpl, rank, chunk);
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, DEFLATE_LEVEL);
    hid_t d = H5Dcreate2(file, name, type, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
    H5Sclose(sp);
    return d;
}

/* Samples per HDF5 chunk along a row of /signals. */
static size_t row_chunk(size_t n) { return n < SIG_CHUNK ? n : (size_t)SIG_CHUNK; }

int reb__ds_zrow_make(const reb_dataset_spec *spec, const reb_ds_example *ex, reb__ds_zrow *z)
{
    memset(z, 0, sizeof *z);
    if (!spec->fixed_length) return REB_OK;
    size_t n = ex->n_samples, ce = row_chunk(n), nc = (n + ce - 1) / ce;
    size_t nbytes = ce * 4;
    uLong bound = compressBound((uLong)nbytes);
    unsigned char *plain = reb__malloc_array(nbytes, 2); /* little-endian bytes, then shuffled */
    z->len = reb__malloc_array(nc, sizeof *z->len);
    z->data = reb__malloc_array(nc, (size_t)bound);
    if (!plain || !z->len || !z->data) {
        free(plain);
        reb__ds_zrow_free(z);
        return REB_ENOMEM;
    }
    unsigned char *shuf = plain + nbytes;
    size_t used = 0;
    for (size_t c = 0; c < nc; c++) {
        /* A chunk past the row's end is padded with the fill value 0, as HDF5 stores it. */
        for (size_t k = 0; k < ce; k++) {
            uint32_t u = 0;
            if (c * ce + k < n) memcpy(&u, &ex->samples[c * ce + k], 4);
            for (int b = 0; b < 4; b++) plain[4 * k + (size_t)b] = (unsigned char)(u >> (8 * b));
        }
        /* HDF5 shuffle filter: byte b of element k goes to b * n_elements + k. */
        for (size_t k = 0; k < ce; k++)
            for (size_t b = 0; b < 4; b++) shuf[b * ce + k] = plain[4 * k + b];
        uLongf zl = bound;
        if (compress2(z->data + used, &zl, shuf, (uLong)nbytes, DEFLATE_LEVEL) != Z_OK) {
            free(plain);
            reb__ds_zrow_free(z);
            return reb__error(REB_EINTERNAL, "zlib: compress2 failed");
        }
        z->len[c] = (size_t)zl;
        used += (size_t)zl;
    }
    free(plain);
    z->n = nc;
    return REB_OK;
}

void reb__ds_zrow_free(reb__ds_zrow *z)
{
    free(z->data);
    free(z->len);
    memset(z, 0, sizeof *z);
}

hid_t reb__ds_h5_create(const char *tmp)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* the library never prints: errors become messages */
    unlink(tmp); /* a leftover of an earlier process with our pid: nobody else uses the name */
    hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
    H5Pset_obj_track_times(fcpl, 0);
    hid_t f = H5Fcreate(tmp, H5F_ACC_EXCL, fcpl, H5P_DEFAULT);
    H5Pclose(fcpl);
    return f;
}

static int write_examples(hid_t f, const reb_dataset_spec *spec, const reb_ds_example *ex,
                          const reb__ds_zrow *z, size_t m, const char *path)
{
    int rc = REB_OK;
    size_t total = 0, total_imp = 0;
    for (size_t k = 0; k < m; k++) {
        total += ex[k].n_samples;
        total_imp += ex[k].n_impacts;
    }
    reb__ds_row *rows = reb__calloc_array(m, sizeof *rows);
    if (!rows) return REB_ENOMEM;
    /* Signals: 2D [m, n] when every example of the spec has the same length, else 1D flat with
     * per-example offset and length in the table. */
    hid_t d;
    if (spec->fixed_length) {
        hsize_t dims[2] = {m, spec->n_samples_fixed};
        hsize_t chunk[2] = {1, row_chunk(spec->n_samples_fixed)};
        d = reb__ds_make_dataset(f, "signals", H5T_IEEE_F32LE, 2, dims, chunk, 0);
    } else {
        hsize_t dims[1] = {total};
        hsize_t chunk[1] = {total < SIG_CHUNK ? (total ? total : 1) : SIG_CHUNK};
        d = reb__ds_make_dataset(f, "signals_flat", H5T_IEEE_F32LE, 1, dims, chunk, 1);
    }
    if (d < 0) rc = h5err("create the signal dataset", path);
    hid_t fsp = d >= 0 ? H5Dget_space(d) : -1;
    uint64_t off = 0, ioff = 0;
    for (size_t k = 0; !rc && k < m; k++) {
        hsize_t start[2], count[2];
        if (spec->fixed_length) {
            start[0] = k, start[1] = 0, count[0] = 1, count[1] = ex[k].n_samples;
        } else {
            start[0] = off, count[0] = ex[k].n_samples;
        }
        if (z && z[k].n) {
            const unsigned char *q = z[k].data;
            for (size_t c = 0; !rc && c < z[k].n; c++) {
                hsize_t at[2] = {k, c * row_chunk(ex[k].n_samples)};
                if (H5Dwrite_chunk(d, H5P_DEFAULT, 0, at, z[k].len[c], q) < 0) rc = h5err("write a signal", path);
                q += z[k].len[c];
            }
        } else {
            hid_t msp = H5Screate_simple(1, &count[spec->fixed_length ? 1 : 0], NULL);
            if (H5Sselect_hyperslab(fsp, H5S_SELECT_SET, start, NULL, count, NULL) < 0 ||
                H5Dwrite(d, H5T_NATIVE_FLOAT, msp, fsp, H5P_DEFAULT, ex[k].samples) < 0)
                rc = h5err("write a signal", path);
            H5Sclose(msp);
        }
        reb__ds_row_from(&rows[k], spec, &ex[k], spec->fixed_length ? 0 : off, ioff);
        off += ex[k].n_samples;
        ioff += ex[k].n_impacts;
    }
    if (fsp >= 0) H5Sclose(fsp);
    if (d >= 0) H5Dclose(d);

    if (!rc) {
        hid_t rt = reb__ds_row_type();
        hsize_t dims[1] = {m}, chunk[1] = {m < 1024 ? m : 1024};
        d = reb__ds_make_dataset(f, "examples", rt, 1, dims, chunk, 0);
        if (d < 0 || H5Dwrite(d, rt, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows) < 0)
            rc = h5err("write the examples table", path);
        if (d >= 0) H5Dclose(d);
        H5Tclose(rt);
    }
    free(rows);
    if (rc) return rc;

    reb__ds_impact_row *ir = reb__malloc_array(total_imp ? total_imp : 1, sizeof *ir);
    if (!ir) return REB_ENOMEM;
    size_t q = 0;
    for (size_t k = 0; k < m; k++)
        for (size_t j = 0; j < ex[k].n_impacts; j++, q++) {
            const reb_impact *im = &ex[k].impacts[j];
            ir[q].example = ex[k].p.example;
            ir[q].index = im->index;
            ir[q].t_s = im->t_s;
            ir[q].start = im->start;
            ir[q].period_s = im->period_s;
            ir[q].shaft_hz = im->shaft_hz;
            ir[q].amplitude = im->amplitude;
        }
    hid_t it = reb__ds_impact_type();
    hsize_t dims[1] = {total_imp}, chunk[1] = {IMP_CHUNK};
    d = reb__ds_make_dataset(f, "impacts", it, 1, dims, chunk, 1);
    if (d < 0 || (total_imp && H5Dwrite(d, it, H5S_ALL, H5S_ALL, H5P_DEFAULT, ir) < 0))
        rc = h5err("write the impacts table", path);
    if (d >= 0) H5Dclose(d);
    H5Tclose(it);
    free(ir);
    return rc;
}

static int write_root_attrs(hid_t f, const reb_dataset_spec *spec, uint64_t first, uint64_t m,
                            uint64_t chunk_index)
{
    char classes[4096];
    size_t o = 0;
    classes[0] = '\0';
    for (size_t c = 0; c < spec->n_classes && o < sizeof classes; c++)
        o += (size_t)snprintf(classes + o, sizeof classes - o, "%s%s", c ? "," : "", spec->classes[c].name);
    int bad = attr_str(f, "format", "rebsim-dataset") | attr_u64(f, "format_version", FORMAT_VERSION) |
              attr_u64(f, "first_example", first) | attr_u64(f, "n_examples", m) |
              attr_u64(f, "total_examples", spec->count) | attr_u64(f, "chunk_index", chunk_index) |
              attr_u64(f, "chunk_examples", spec->chunk) | attr_u64(f, "master_seed", spec->seed) |
              attr_str(f, "classes", classes) | attr_str(f, "spec", spec->canonical) |
              attr_str(f, "checksum", "FNV-1a 64 over the little-endian float32 samples") |
              attr_str(f, "pulse_builtin", reb_pulse_builtin_label());
    return bad ? -1 : 0;
}

int reb__ds_write_file(const reb_dataset_spec *spec, const char *dir, const char *name,
                       const reb_ds_example *ex, const reb__ds_zrow *z, size_t m, uint64_t chunk_index)
{
    char tmp[4096];
    reb__ds_tmp_name(tmp, sizeof tmp, dir, name);
    hid_t f = reb__ds_h5_create(tmp);
    if (f < 0) return h5err("create the file", tmp);
    int rc = write_examples(f, spec, ex, z, m, tmp);
    if (!rc && write_root_attrs(f, spec, m ? ex[0].p.example : 0, m, chunk_index) != 0)
        rc = h5err("write the attributes", tmp);
    if (H5Fclose(f) < 0 && !rc) rc = h5err("close the file", tmp);
    if (rc) {
        unlink(tmp);
        return rc;
    }
    return reb__ds_publish(tmp, dir, name);
}

int reb_dataset_write_example(const reb_dataset_spec *spec, const reb_ds_example *ex, const char *path)
{
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    const char *name = path;
    if (slash) {
        *slash = '\0';
        name = slash + 1;
        if (!dir[0]) snprintf(dir, sizeof dir, "/");
    } else {
        snprintf(dir, sizeof dir, ".");
    }
    return reb__ds_write_file(spec, dir, name, ex, NULL, 1, (uint64_t)-1);
}

/* ---------------------------------------------------------------------------------------------
 * Reading
 * ------------------------------------------------------------------------------------------ */

/* What one read from the HDF5 file at path may honestly need in memory: deflate expands at most
 * 1032 : 1, so a table or signal claiming more than 1032 x the file size (plus 1 MiB for small
 * files) is a lie of the file's metadata (a crafted chunk claiming 10^9 rows), refused before any
 * allocation. */
static uint64_t h5_read_cap(const char *path)
{
    struct stat st;
    if (stat(path, &st) != 0 || st.st_size < 0) return 0;
    const uint64_t sz = (uint64_t)st.st_size;
    return sz > UINT64_MAX / 2048u ? UINT64_MAX : sz * 1032u + (1u << 20);
}

int reb__ds_read_table(const char *path, reb__ds_row **rows, size_t *n, uint64_t *first)
{
    *rows = NULL;
    *n = 0;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) return reb__error(REB_EIO, "HDF5: cannot open '%s'", path);
    int rc = REB_OK;
    uint64_t m = 0;
    if (read_attr_u64(f, "first_example", first) || read_attr_u64(f, "n_examples", &m))
        rc = reb__error(REB_EFORMAT, "'%s': not a rebsim dataset chunk (attributes missing)", path);
    hid_t d = rc ? -1 : H5Dopen2(f, "examples", H5P_DEFAULT);
    if (!rc && d < 0) rc = reb__error(REB_EFORMAT, "'%s': no examples table", path);
    if (!rc) {
        hid_t sp = H5Dget_space(d);
        hsize_t dims[1] = {0};
        H5Sget_simple_extent_dims(sp, dims, NULL);
        H5Sclose(sp);
        if (dims[0] != m) rc = reb__error(REB_EFORMAT, "'%s': table has %llu rows, n_examples %llu", path,
                                          (unsigned long long)dims[0], (unsigned long long)m);
        else if (m > h5_read_cap(path) / sizeof(reb__ds_row))
            rc = reb__error(REB_EFORMAT, "'%s': the table claims %llu rows, more than the file can hold", path,
                            (unsigned long long)m);
    }
    if (!rc) {
        *rows = reb__calloc_array(m ? m : 1, sizeof **rows);
        if (!*rows) rc = REB_ENOMEM;
    }
    if (!rc) {
        hid_t rt = reb__ds_row_type();
        if (H5Dread(d, rt, H5S_ALL, H5S_ALL, H5P_DEFAULT, *rows) < 0)
            rc = reb__error(REB_EFORMAT, "HDF5: cannot read the examples table of '%s'", path);
        H5Tclose(rt);
    }
    if (d >= 0) H5Dclose(d);
    H5Fclose(f);
    if (rc) {
        free(*rows);
        *rows = NULL;
        return rc;
    }
    *n = m;
    return REB_OK;
}

/* Checksum the samples of every row of an open chunk file; *bad counts mismatches. */
static int check_signals(const char *path, const reb__ds_row *rows, size_t m, size_t *bad, long *first_bad,
                         char *detail, size_t dlen)
{
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) return reb__error(REB_EIO, "HDF5: cannot open '%s'", path);
    int flat = H5Lexists(f, "signals_flat", H5P_DEFAULT) > 0;
    hid_t d = H5Dopen2(f, flat ? "signals_flat" : "signals", H5P_DEFAULT);
    int rc = d < 0 ? reb__error(REB_EFORMAT, "'%s': no signal dataset", path) : REB_OK;
    hid_t fsp = d >= 0 ? H5Dget_space(d) : -1;
    hsize_t ext[2] = {0, 0};
    if (fsp >= 0 && H5Sget_simple_extent_ndims(fsp) == (flat ? 1 : 2)) H5Sget_simple_extent_dims(fsp, ext, NULL);
    const uint64_t read_cap = h5_read_cap(path);
    float *buf = NULL;
    size_t cap = 0;
    for (size_t k = 0; !rc && k < m; k++) {
        size_t n = (size_t)rows[k].n_samples;
        /* a row's length against the dataset and the file, before the buffer is sized by it */
        int fits = flat ? rows[k].offset <= ext[0] && rows[k].n_samples <= ext[0] - rows[k].offset
                        : k < ext[0] && rows[k].n_samples <= ext[1];
        if (!fits || rows[k].n_samples > read_cap / sizeof(float)) {
            if (*first_bad < 0) {
                *first_bad = (long)rows[k].example;
                snprintf(detail, dlen, "example %llu: its table row claims %llu samples the signal dataset does not "
                         "hold", (unsigned long long)rows[k].example, (unsigned long long)rows[k].n_samples);
            }
            (*bad)++;
            continue;
        }
        if (n > cap) {
            float *nb = reb__realloc_array(buf, n, sizeof(float));
            if (!nb) {
                rc = REB_ENOMEM;
                break;
            }
            buf = nb;
            cap = n;
        }
        hsize_t start[2] = {flat ? rows[k].offset : k, 0}, count[2] = {flat ? n : 1, n};
        hid_t msp = H5Screate_simple(1, &count[flat ? 0 : 1], NULL);
        int ok = H5Sselect_hyperslab(fsp, H5S_SELECT_SET, start, NULL, count, NULL) >= 0 &&
                 H5Dread(d, H5T_NATIVE_FLOAT, msp, fsp, H5P_DEFAULT, buf) >= 0;
        H5Sclose(msp);
        uint64_t h = ok ? reb_dataset_checksum(buf, n) : 0;
        if (!ok || h != rows[k].checksum) {
            if (*first_bad < 0) {
                *first_bad = (long)rows[k].example;
                /* the chunk file's own name says where; the folder is the one being verified */
                const char *slash = strrchr(path, '/');
                const char *file = slash ? slash + 1 : path;
                if (ok)
                    snprintf(detail, dlen, "example %llu in %.160s: checksum %016llx, table says %016llx",
                             (unsigned long long)rows[k].example, file, (unsigned long long)h,
                             (unsigned long long)rows[k].checksum);
                else
                    snprintf(detail, dlen, "example %llu in %.160s: samples unreadable (corrupt data)",
                             (unsigned long long)rows[k].example, file);
            }
            (*bad)++;
        }
    }
    free(buf);
    if (fsp >= 0) H5Sclose(fsp);
    if (d >= 0) H5Dclose(d);
    H5Fclose(f);
    return rc;
}

static void row_to_params(const reb_dataset_spec *spec, const reb__ds_row *r, reb_ds_params *p)
{
    memset(p, 0, sizeof *p);
    p->example = r->example;
    p->seed = r->seed;
    p->class_index = (size_t)r->class_index < spec->n_classes ? (size_t)r->class_index : 0;
    p->fault = spec->classes[p->class_index].fault;
    p->fs_hz = r->fs_hz;
    p->duration_s = r->duration_s;
    p->speed_kind = 0;
    for (int k = 0; k < 4; k++)
        if (strcmp(r->speed, reb__ds_speed_name(k)) == 0) p->speed_kind = k;
    p->shaft_hz = r->shaft_hz;
    p->fm_amp_hz = r->fm_amp_hz;
    p->fm_rate_hz = r->fm_rate_hz;
    p->fm_phase_rad = r->fm_phase_rad;
    p->end_hz = r->end_hz;
    p->random_spread_hz = r->random_spread_hz;
    p->random_bw_hz = r->random_bw_hz;
    p->order = r->order;
    p->jitter = r->jitter;
    p->start_phase = r->start_phase;
    p->snr_db = r->snr_db;
    p->severity = r->severity;
    p->amp_scatter = r->amp_scatter;
    p->load_zone_depth = r->load_zone_depth;
    p->pulse_index = (size_t)r->pulse;
    p->pulse_mode = strcmp(r->pulse_mode, "overlap") == 0;
    p->amp_mode = strcmp(r->amp_mode, "none") == 0;
    p->n_samples = (size_t)r->n_samples;
    p->background_gain = r->background_gain;
    p->background_offset = (size_t)r->background_offset;
}

int reb_dataset_read_example(const reb_dataset_spec *spec, const char *out_dir, size_t i, float **x,
                             size_t *n, reb_ds_params *p, uint64_t *checksum)
{
    *x = NULL;
    *n = 0;
    if (i >= spec->count) return reb__error(REB_ERANGE, "example %zu: the spec has %zu examples", i, spec->count);
    char path[4096], name[64];
    size_t c = i / spec->chunk, k = i % spec->chunk;
    reb__ds_chunk_name(name, sizeof name, c);
    snprintf(path, sizeof path, "%s/%s", out_dir, name);
    reb__ds_row *rows;
    size_t m;
    uint64_t first;
    int rc = reb__ds_read_table(path, &rows, &m, &first);
    if (rc) return rc;
    if (k >= m || rows[k].example != i) {
        free(rows);
        return reb__error(REB_EFORMAT, "'%s': row %zu does not hold example %zu", path, k, i);
    }
    size_t ns = (size_t)rows[k].n_samples;
    if (rows[k].n_samples > h5_read_cap(path) / sizeof(float)) {
        free(rows);
        return reb__error(REB_EFORMAT, "'%s': example %zu claims %zu samples, more than the file can hold", path, i, ns);
    }
    float *buf = reb__malloc_array(ns ? ns : 1, sizeof(float));
    hid_t f = buf ? H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT) : -1;
    int flat = f >= 0 && H5Lexists(f, "signals_flat", H5P_DEFAULT) > 0;
    hid_t d = f >= 0 ? H5Dopen2(f, flat ? "signals_flat" : "signals", H5P_DEFAULT) : -1;
    hid_t fsp = d >= 0 ? H5Dget_space(d) : -1;
    hsize_t start[2] = {flat ? rows[k].offset : k, 0}, count[2] = {flat ? ns : 1, ns};
    hid_t msp = H5Screate_simple(1, &count[flat ? 0 : 1], NULL);
    if (!buf) rc = REB_ENOMEM;
    else if (fsp < 0 || H5Sselect_hyperslab(fsp, H5S_SELECT_SET, start, NULL, count, NULL) < 0 ||
             H5Dread(d, H5T_NATIVE_FLOAT, msp, fsp, H5P_DEFAULT, buf) < 0)
        rc = reb__error(REB_EFORMAT, "HDF5: cannot read example %zu from '%s'", i, path);
    H5Sclose(msp);
    if (fsp >= 0) H5Sclose(fsp);
    if (d >= 0) H5Dclose(d);
    if (f >= 0) H5Fclose(f);
    if (!rc) {
        if (p) row_to_params(spec, &rows[k], p);
        if (checksum) *checksum = rows[k].checksum;
        *x = buf;
        *n = ns;
    } else {
        free(buf);
    }
    free(rows);
    return rc;
}

/* One virtual dataset joining `src` of every chunk file: chunk c's rows go to [start[c],
 * start[c] + count[c]) of the first dimension (rank 2: whole rows of n_cols). */
static int vds(hid_t f, const char *src, hid_t type, int rank, hsize_t total, hsize_t n_cols, size_t nc,
               const hsize_t *start, const hsize_t *count)
{
    hsize_t dims[2] = {total, n_cols};
    hid_t vsp = H5Screate_simple(rank, dims, NULL);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(dcpl, 0);
    int bad = vsp < 0 || dcpl < 0;
    char name[64];
    for (size_t c = 0; !bad && c < nc; c++) {
        if (count[c] == 0) continue;
        hsize_t at[2] = {start[c], 0}, cnt[2] = {count[c], n_cols};
        hid_t ssp = H5Screate_simple(rank, cnt, NULL);
        reb__ds_chunk_name(name, sizeof name, c);
        /* Relative source names resolve against the index file's folder (H5Pset_virtual). */
        bad = H5Sselect_hyperslab(vsp, H5S_SELECT_SET, at, NULL, cnt, NULL) < 0 ||
              H5Pset_virtual(dcpl, vsp, name, src, ssp) < 0;
        H5Sclose(ssp);
    }
    hid_t d = bad ? -1 : H5Dcreate2(f, src + 1, type, vsp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (d >= 0) H5Dclose(d);
    if (dcpl >= 0) H5Pclose(dcpl);
    if (vsp >= 0) H5Sclose(vsp);
    return d < 0 ? -1 : 0;
}

/* OUT/index.h5: virtual datasets /examples, /impacts and (2D layout) /signals over all chunk files,
 * so one file opens the whole dataset. */
static int write_index(const reb_dataset_spec *spec, const char *out_dir, size_t nc, const hsize_t *ex_start,
                       const hsize_t *ex_count, const hsize_t *imp_start, const hsize_t *imp_count)
{
    char tmp[4096];
    reb__ds_tmp_name(tmp, sizeof tmp, out_dir, "index.h5");
    hid_t f = reb__ds_h5_create(tmp);
    if (f < 0) return h5err("create the file", tmp);
    hsize_t n_imp = nc ? imp_start[nc - 1] + imp_count[nc - 1] : 0;
    hid_t rt = reb__ds_row_type(), it = reb__ds_impact_type();
    int bad = vds(f, "/examples", rt, 1, spec->count, 1, nc, ex_start, ex_count) ||
              vds(f, "/impacts", it, 1, n_imp, 1, nc, imp_start, imp_count) ||
              (spec->fixed_length &&
               vds(f, "/signals", H5T_IEEE_F32LE, 2, spec->count, spec->n_samples_fixed, nc, ex_start, ex_count)) ||
              write_root_attrs(f, spec, 0, spec->count, (uint64_t)-1) != 0 ||
              attr_str(f, "index", "virtual datasets over data-*.h5 in this folder") != 0;
    H5Tclose(rt);
    H5Tclose(it);
    if (H5Fclose(f) < 0) bad = 1;
    if (bad) {
        unlink(tmp);
        return h5err("write the virtual datasets", tmp);
    }
    return reb__ds_publish(tmp, out_dir, "index.h5");
}

int reb_dataset_write_manifest(const reb_dataset_spec *spec, const char *out_dir, int *complete)
{
    *complete = 0;
    size_t nc = reb_dataset_spec_n_chunks(spec);
    char path[4096], name[64];
    for (size_t c = 0; c < nc; c++) {
        reb__ds_chunk_name(name, sizeof name, c);
        snprintf(path, sizeof path, "%s/%s", out_dir, name);
        if (access(path, F_OK) != 0) return REB_OK;
    }
    size_t cap = 1 << 16, len = 0;
    char *text = malloc(cap);
    hsize_t *ranges = reb__calloc_array(nc, 4 * sizeof(hsize_t));
    if (!text || !ranges) {
        free(text);
        free(ranges);
        return reb__error(REB_ENOMEM, "out of memory");
    }
    hsize_t *ex_start = ranges, *ex_count = ranges + nc, *imp_start = ranges + 2 * nc, *imp_count = ranges + 3 * nc;
    len = (size_t)snprintf(text, cap, "%s\n", reb_dataset_manifest_header());
    int rc = REB_OK;
    for (size_t c = 0; !rc && c < nc; c++) {
        reb__ds_chunk_name(name, sizeof name, c);
        snprintf(path, sizeof path, "%s/%s", out_dir, name);
        reb__ds_row *rows;
        size_t m;
        uint64_t first;
        if ((rc = reb__ds_read_table(path, &rows, &m, &first))) break;
        ex_start[c] = first;
        ex_count[c] = m;
        imp_start[c] = c ? imp_start[c - 1] + imp_count[c - 1] : 0;
        for (size_t k = 0; !rc && k < m; k++) {
            imp_count[c] += rows[k].n_impacts;
            if (cap - len < 2048) {
                char *nt = realloc(text, cap * 2);
                if (!nt) {
                    rc = reb__error(REB_ENOMEM, "out of memory");
                    break;
                }
                text = nt;
                cap *= 2;
            }
            reb_ds_params p;
            row_to_params(spec, &rows[k], &p);
            int w = reb_dataset_manifest_row(text + len, cap - len - 1, spec, &p, name, k,
                                             (size_t)rows[k].n_impacts, rows[k].checksum);
            if (w < 0) rc = w;
            else {
                len += (size_t)w;
                text[len++] = '\n';
            }
        }
        free(rows);
    }
    /* The index first, then SHA256SUMS of every file (the manifest's from its text): manifest.csv
     * appears last and marks a complete folder. */
    if (!rc) rc = write_index(spec, out_dir, nc, ex_start, ex_count, imp_start, imp_count);
    reb__ds_sum *sums = rc ? NULL : reb__calloc_array(nc + 3, sizeof *sums);
    if (!rc && !sums) rc = REB_ENOMEM;
    for (size_t c = 0; !rc && c < nc; c++) {
        reb__ds_chunk_name(name, sizeof name, c);
        rc = reb__ds_sum_file(out_dir, name, &sums[c]);
    }
    if (!rc) rc = reb__ds_sum_file(out_dir, "index.h5", &sums[nc]);
    if (!rc) {
        snprintf(sums[nc + 1].name, sizeof sums[nc + 1].name, "manifest.csv");
        reb_sha256(text, len, sums[nc + 1].hex);
        rc = reb__ds_sum_file(out_dir, "spec.json", &sums[nc + 2]);
    }
    if (!rc) rc = reb__ds_write_sums(out_dir, sums, nc + 3);
    free(sums);
    if (!rc) {
        snprintf(path, sizeof path, "%s/manifest.csv", out_dir);
        rc = reb_file_write_atomic(path, text, len);
    }
    free(text);
    free(ranges);
    if (!rc) *complete = 1;
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * SHA256SUMS: the SHA-256 of every file of the folder, as `sha256sum -c` reads it
 * ------------------------------------------------------------------------------------------ */

typedef struct {
    reb__ds_sum *e;
    size_t n, cap;
} sum_list;

static int sums_add(sum_list *l, const char *name, const char *hex)
{
    if (l->n == l->cap) {
        size_t nc = l->cap ? 2 * l->cap : 16;
        reb__ds_sum *ne = reb__realloc_array(l->e, nc, sizeof *ne);
        if (!ne) return REB_ENOMEM;
        l->e = ne;
        l->cap = nc;
    }
    reb__ds_sum *x = &l->e[l->n++];
    memset(x, 0, sizeof *x);
    snprintf(x->name, sizeof x->name, "%s", name);
    snprintf(x->hex, sizeof x->hex, "%s", hex);
    return REB_OK;
}

/* Write out_dir/SHA256SUMS atomically: "<hex>  <name>\n" per entry, in the order given. */
int reb__ds_write_sums(const char *out_dir, const reb__ds_sum *files, size_t n)
{
    size_t cap = 128 * (n + 1), len = 0;
    char *text = reb__malloc_array(cap, 1);
    if (!text) return REB_ENOMEM;
    for (size_t i = 0; i < n; i++)
        len += (size_t)snprintf(text + len, cap - len, "%s  %s\n", files[i].hex, files[i].name);
    char path[4200];
    snprintf(path, sizeof path, "%s/" REB__DS_SUMS, out_dir);
    int rc = reb_file_write_atomic(path, text, len);
    free(text);
    return rc;
}

int reb__ds_sum_file(const char *out_dir, const char *name, reb__ds_sum *out)
{
    char path[4200];
    snprintf(out->name, sizeof out->name, "%s", name);
    snprintf(path, sizeof path, "%s/%s", out_dir, name);
    return reb_file_sha256(path, out->hex, NULL);
}

/* Read out_dir/SHA256SUMS: 1 read, 0 absent, < 0 malformed (message in detail). */
static int sums_read(const char *out_dir, sum_list *l, char *detail, size_t dlen)
{
    char path[4200], line[512];
    snprintf(path, sizeof path, "%s/" REB__DS_SUMS, out_dir);
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    int rc = 1;
    for (size_t ln = 1; fgets(line, sizeof line, f); ln++) {
        char hex[65], name[64];
        size_t k = strlen(line);
        int ok = k > 67 && line[k - 1] == '\n' && sscanf(line, "%64[0-9a-f]  %63s", hex, name) == 2 &&
                 strlen(hex) == 64 && strchr(name, '/') == NULL;
        if (!ok || sums_add(l, name, hex) != REB_OK) {
            snprintf(detail, dlen, REB__DS_SUMS " line %zu is not '<sha256>  <file>'", ln);
            rc = -1;
            break;
        }
    }
    fclose(f);
    return rc;
}

static reb__ds_sum *sums_find(sum_list *l, const char *name)
{
    for (size_t i = 0; i < l->n; i++)
        if (strcmp(l->e[i].name, name) == 0) return &l->e[i];
    return NULL;
}

static void note(reb_dataset_verify_report *rep, size_t *counter, const char *fmt, const char *a)
{
    (*counter)++;
    if (!rep->detail[0]) snprintf(rep->detail, sizeof rep->detail, fmt, a);
}

/* Every file SHA256SUMS lists must have its SHA-256; files_bad counts the rest. The first problem
 * goes to sha_detail: the checks of content that follow can say more precisely what changed. */
static void check_listed(const char *out_dir, sum_list *l, reb_dataset_verify_report *rep, char *sha_detail,
                         size_t len)
{
    char path[4200], hex[65];
    for (size_t i = 0; i < l->n; i++) {
        snprintf(path, sizeof path, "%s/%s", out_dir, l->e[i].name);
        int rc = reb_file_sha256(path, hex, NULL);
        if (rc == REB_OK && strcmp(hex, l->e[i].hex) == 0) continue;
        rep->files_bad++;
        if (!sha_detail[0])
            snprintf(sha_detail, len, rc ? "%s missing or unreadable (listed in " REB__DS_SUMS ")"
                                         : "%s: its SHA-256 differs from " REB__DS_SUMS " (changed or corrupt)",
                     l->e[i].name);
    }
}

/* A file that must be covered by SHA256SUMS. */
static void check_covered(sum_list *l, int have_sums, const char *name, reb_dataset_verify_report *rep)
{
    if (have_sums && !sums_find(l, name))
        note(rep, &rep->files_bad, "%s is not covered by " REB__DS_SUMS, name);
}

/* OUT/wav/example-IIIIIIII.wav: the samples of each must give the table's checksum. */
static void check_wavs(const char *out_dir, size_t n, const uint64_t *tsum, const unsigned char *tseen,
                       reb_dataset_verify_report *rep)
{
    char dir[4200], path[4400];
    snprintf(dir, sizeof dir, "%s/wav", out_dir);
    DIR *d = opendir(dir);
    if (!d) return;
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        if (e->d_name[0] == '.') continue; /* temporaries of a run still writing */
        unsigned long long i;
        int end = 0;
        if (sscanf(e->d_name, "example-%8llu.wav%n", &i, &end) != 1 || e->d_name[end] != '\0' || i >= n ||
            !tseen[i]) {
            note(rep, &rep->files_bad, "wav/%.180s is not a WAV of an example of this dataset", e->d_name);
            continue;
        }
        snprintf(path, sizeof path, "%.4096s/%.255s", dir, e->d_name);
        reb_read_options o = reb_read_options_default();
        o.kind = REB_FILE_SNDFILE;
        reb_signal sg;
        int same = 0;
        if (reb_signal_read(&sg, path, &o) == REB_OK) {
            float *x = reb__malloc_array(sg.n ? sg.n : 1, sizeof *x);
            if (x) {
                for (size_t k = 0; k < sg.n; k++) x[k] = (float)sg.x[k];
                same = reb_dataset_checksum(x, sg.n) == tsum[i];
            }
            free(x);
            reb_signal_free(&sg);
        }
        if (!same) note(rep, &rep->files_bad, "wav/%.180s does not hold its example's samples (checksum)", e->d_name);
    }
    closedir(d);
}

int reb_dataset_verify(const char *out_dir, reb_dataset_verify_report *rep)
{
    memset(rep, 0, sizeof *rep);
    rep->first_bad = -1;
    char path[4096], name[64];
    /* every file's SHA-256 first: it needs nothing else to be sound */
    sum_list sums = {NULL, 0, 0};
    int have_sums = sums_read(out_dir, &sums, rep->detail, sizeof rep->detail);
    if (have_sums < 0) rep->files_bad++;
    char sha_detail[sizeof rep->detail] = "";
    if (have_sums > 0) check_listed(out_dir, &sums, rep, sha_detail, sizeof sha_detail);
    snprintf(path, sizeof path, "%s/spec.json", out_dir);
    if (access(path, R_OK) != 0) {
        snprintf(path, sizeof path, "%s/run.h5", out_dir);
        int rtf = access(path, F_OK) == 0;
        int rc = REB_OK;
        if (!rtf)
            rc = reb__error(REB_EIO, "'%s': no spec.json (not a dataset folder)", out_dir);
        else { /* a run to failure: run.h5 and windows.csv, both covered */
            if (have_sums == 0) note(rep, &rep->files_bad, "%s missing (no checksum of the files)", REB__DS_SUMS);
            check_covered(&sums, have_sums > 0, "run.h5", rep);
            check_covered(&sums, have_sums > 0, "windows.csv", rep);
            if (!rep->detail[0]) snprintf(rep->detail, sizeof rep->detail, "%s", sha_detail);
        }
        free(sums.e);
        return rc;
    }
    reb_dataset_spec *spec;
    int rc = reb_dataset_spec_load(&spec, path);
    if (rc) {
        free(sums.e);
        return reb__error_context(REB_EINVAL, "%s: ", path);
    }
    if (have_sums == 0) note(rep, &rep->files_bad, "%s missing (no checksum of the files)", REB__DS_SUMS);
    size_t n = spec->count, nc = reb_dataset_spec_n_chunks(spec);
    rep->expected = n;
    check_covered(&sums, have_sums > 0, "spec.json", rep);
    check_covered(&sums, have_sums > 0, "index.h5", rep);
    check_covered(&sums, have_sums > 0, "manifest.csv", rep);
    uint64_t *tsum = reb__calloc_array(n ? n : 1, sizeof *tsum);
    unsigned char *tseen = reb__calloc_array(n ? n : 1, 1);
    char *line = NULL, *want = reb__malloc_array(8192, 1);
    size_t line_cap = 0;
    FILE *mf = NULL;
    if (!tsum || !tseen || !want) {
        rc = REB_ENOMEM;
        goto done;
    }
    /* manifest.csv, line by line in example order: each must be the row the chunk table gives */
    snprintf(path, sizeof path, "%s/manifest.csv", out_dir);
    mf = fopen(path, "r");
    if (!mf) note(rep, &rep->manifest_bad, "%s missing", "manifest.csv");
    ssize_t got = mf ? getline(&line, &line_cap, mf) : -1;
    if (mf && (got <= 0 || strncmp(line, reb_dataset_manifest_header(), strlen(reb_dataset_manifest_header())) != 0 ||
               line[strlen(reb_dataset_manifest_header())] != '\n'))
        note(rep, &rep->manifest_bad, "%s: the header line differs", "manifest.csv");
    for (size_t c = 0; c < nc; c++) {
        reb__ds_chunk_name(name, sizeof name, c);
        snprintf(path, sizeof path, "%s/%s", out_dir, name);
        check_covered(&sums, have_sums > 0, name, rep);
        const size_t m_spec = (c + 1) * spec->chunk <= n ? spec->chunk : n - c * spec->chunk;
        reb__ds_row *rows;
        size_t m;
        uint64_t first;
        if (access(path, F_OK) != 0 || reb__ds_read_table(path, &rows, &m, &first) != REB_OK) {
            rep->missing_chunks++;
            if (!rep->detail[0]) snprintf(rep->detail, sizeof rep->detail, "chunk %s missing or unreadable", name);
            for (size_t k = 0; mf && k < m_spec; k++) got = getline(&line, &line_cap, mf);
            continue;
        }
        size_t bad = 0;
        if (check_signals(path, rows, m, &bad, &rep->first_bad, rep->detail, sizeof rep->detail) != REB_OK) {
            rep->missing_chunks++;
            if (!rep->detail[0]) snprintf(rep->detail, sizeof rep->detail, "%s: signals unreadable", name);
        }
        rep->bad_checksum += bad;
        for (size_t k = 0; k < m; k++) {
            uint64_t ex = rows[k].example;
            got = mf ? getline(&line, &line_cap, mf) : -1;
            if (ex != c * spec->chunk + k || ex >= n) {
                rep->manifest_bad++;
                if (!rep->detail[0])
                    snprintf(rep->detail, sizeof rep->detail, "%s row %zu holds example %llu", name, k,
                             (unsigned long long)ex);
                continue;
            }
            rep->found++;
            tsum[ex] = rows[k].checksum;
            tseen[ex] = 1;
            /* the table row against the spec: labels and parameters are what the spec gives */
            reb_ds_params from_table, from_spec;
            row_to_params(spec, &rows[k], &from_table);
            char have[8192];
            int w1 = reb_dataset_manifest_row(have, sizeof have, spec, &from_table, name, k, (size_t)rows[k].n_impacts,
                                              rows[k].checksum);
            int w2 = reb_dataset_example_params(spec, (size_t)ex, &from_spec) == REB_OK
                         ? reb_dataset_manifest_row(want, 8192, spec, &from_spec, name, k, (size_t)rows[k].n_impacts,
                                                    rows[k].checksum)
                         : -1;
            if (w1 < 0 || w2 < 0 || strcmp(have, want) != 0 ||
                strcmp(rows[k].class_name, spec->classes[from_spec.class_index].name) != 0) {
                rep->rows_bad++;
                if (rep->first_bad < 0) rep->first_bad = (long)ex;
                if (!rep->detail[0])
                    snprintf(rep->detail, sizeof rep->detail,
                             "example %llu in %s: its label or parameters differ from what spec.json gives",
                             (unsigned long long)ex, name);
            }
            /* the manifest line: exactly that row */
            if (!mf) continue;
            if (got > 0 && line[got - 1] == '\n') line[--got] = '\0';
            if (got < 0 || w1 < 0 || strcmp(line, have) != 0) {
                rep->manifest_bad++;
                if (rep->first_bad < 0) rep->first_bad = (long)ex;
                if (!rep->detail[0])
                    snprintf(rep->detail, sizeof rep->detail, "example %llu: its manifest.csv line differs from %s",
                             (unsigned long long)ex, name);
            }
        }
        free(rows);
    }
    if (mf && getline(&line, &line_cap, mf) >= 0) note(rep, &rep->manifest_bad, "%s has lines after the last example",
                                                        "manifest.csv");
    check_wavs(out_dir, n, tsum, tseen, rep);
    if (!rep->detail[0]) snprintf(rep->detail, sizeof rep->detail, "%s", sha_detail);
done:
    if (mf) fclose(mf);
    free(line);
    free(want);
    free(tsum);
    free(tseen);
    free(sums.e);
    reb_dataset_spec_destroy(spec);
    return rc;
}
