/* Private: HDF5 records and chunk-file helpers of the dataset module. Not installed.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_DATASET_H5_INTERNAL_H
#define REB_DATASET_H5_INTERNAL_H

#include <hdf5.h>
#include <stddef.h>
#include <stdint.h>

#include "rebsim/dataset.h"

/* One row of /examples (HDF5 compound; field names as the manifest columns). */
typedef struct {
    uint64_t example;
    int32_t class_index;
    char class_name[32];
    char fault[16];
    uint64_t seed, checksum, n_samples, offset, n_impacts, impact_offset;
    double fs_hz, duration_s;
    char speed[16];
    double shaft_hz, fm_amp_hz, fm_rate_hz, fm_phase_rad, end_hz, random_spread_hz, random_bw_hz;
    double order, jitter, start_phase, snr_db, severity, amp_scatter, load_zone_depth;
    int32_t pulse;
    char pulse_mode[16], amp_mode[16];
    double background_gain;
    uint64_t background_offset;
} reb__ds_row;

/* One row of /impacts. */
typedef struct {
    uint64_t example, index;
    double t_s;
    uint64_t start;
    double period_s, shaft_hz, amplitude;
} reb__ds_impact_row;

hid_t reb__ds_row_type(void);
hid_t reb__ds_impact_type(void);
void reb__ds_row_from(reb__ds_row *r, const reb_dataset_spec *spec, const reb_ds_example *ex,
                      uint64_t offset, uint64_t impact_offset);

/* SHA256SUMS: the SHA-256 of every file of a finished folder, in the format `sha256sum -c` reads
 * ("<64 hex>  <name>" per line), written just before the file that marks completion
 * (manifest.csv; windows.csv of a run to failure) and checked by reb_dataset_verify. */
#define REB__DS_SUMS "SHA256SUMS"
typedef struct {
    char name[64];
    char hex[65];
} reb__ds_sum;
/* The SHA-256 of out_dir/name into *out (REB_OK, REB_EIO). */
int reb__ds_sum_file(const char *out_dir, const char *name, reb__ds_sum *out);
/* Write out_dir/SHA256SUMS atomically. REB_OK, REB_EIO, REB_ENOMEM. */
int reb__ds_write_sums(const char *out_dir, const reb__ds_sum *files, size_t n);

/* Lock OUT for a run (io_internal.h's advisory folder lock): exclusive (a run to failure: one
 * process) or shared (the shards of one dataset). The exclusive lock is tried first either way and,
 * when no other run holds the folder, the temporaries of dead runs are removed under it before a
 * shared lock takes its place (tried for up to 2 s: another shard holds the exclusive one during
 * its own sweep). *fd (close with reb__dir_unlock) holds the lock. REB_OK, or REB_EIO
 * "'OUT' is in use by another rebsim run" (an output set of another command, or another run to
 * failure, holds it). */
int reb__ds_lock(const char *dir, int exclusive, int *fd);

/* "<dir>/.<name>.tmp-<pid>-hdf5ds", and its publication as <dir>/<name> (fsync, rename, fsync dir;
 * the temporary is removed on failure). */
void reb__ds_tmp_name(char *buf, size_t len, const char *dir, const char *name);
int reb__ds_publish(const char *tmp, const char *dir, const char *name);

/* Create an HDF5 file without timestamps (byte-reproducible); HDF5's error printing is off. */
hid_t reb__ds_h5_create(const char *tmp);

/* A chunked, shuffled, deflated dataset without timestamps; unlimited: first dimension extendable. */
hid_t reb__ds_make_dataset(hid_t file, const char *name, hid_t type, int rank, const hsize_t *dims,
                           const hsize_t *chunk, int unlimited);

/* The HDF5 chunks of one example's row of /signals, already filtered (shuffle, then deflate) by
 * a worker thread, so that the single writer only copies bytes (H5Dwrite_chunk): compression is
 * the bulk of the writing cost and would otherwise serialise the run. n = 0: not prepared (the
 * writer then filters through HDF5). */
typedef struct {
    unsigned char *data; /* all chunks back to back */
    size_t *len;         /* n chunk sizes in bytes */
    size_t n;
} reb__ds_zrow;

/* Prepare z for ex when the spec has the 2D layout; z->n = 0 otherwise. REB_OK or REB_ENOMEM /
 * REB_EINTERNAL (zlib). */
int reb__ds_zrow_make(const reb_dataset_spec *spec, const reb_ds_example *ex, reb__ds_zrow *z);
void reb__ds_zrow_free(reb__ds_zrow *z);

/* Write examples ex[0..m) atomically to <dir>/<name>; z[m] may be NULL. */
int reb__ds_write_file(const reb_dataset_spec *spec, const char *dir, const char *name,
                       const reb_ds_example *ex, const reb__ds_zrow *z, size_t m, uint64_t chunk_index);

/* Read the /examples table of a chunk file (*rows malloc'ed). */
int reb__ds_read_table(const char *path, reb__ds_row **rows, size_t *n, uint64_t *first);

#endif
