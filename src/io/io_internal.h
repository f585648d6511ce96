/* Private helpers of the io module. Not installed.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_IO_INTERNAL_H
#define REB_IO_INTERNAL_H

#include <locale.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <sys/types.h>

#include "rebsim/io.h"

/* strerror(errnum) into buf (thread-safe); returns buf. */
const char *reb__strerror(int errnum, char *buf, size_t len);

/* Switch this thread to the "C" numeric locale (strtod/printf use '.' whatever the program set
 * with setlocale); returns what to give back to reb__c_locale_end. Never fails: without a C locale
 * object the current locale is kept. */
locale_t reb__c_locale_begin(void);
void reb__c_locale_end(locale_t old);

/* Case-insensitive ASCII comparison (no locale). */
int reb__strcasecmp(const char *a, const char *b);

/* Extension of path's last component, without the dot ("" if none). Points into path. */
const char *reb__path_ext(const char *path);

/* Newly allocated copy of s (NULL with REB_ENOMEM message on failure). */
char *reb__strdup(const char *s);

/* Newly allocated "<dir of path>/.<base>.tmp-<pid>-XXXXXX" created with mkstemp (mode 0644);
 * *fd gets the open descriptor. REB_EIO naming the folder and system error on failure. */
int reb__tmp_create(const char *path, char **tmp_path, int *fd);

/* An advisory lock (flock, non-blocking) on folder dir for a run: exclusive (one writer: output
 * sets) or shared (the shards of one dataset). *fd holds it until reb__dir_unlock. REB_EIO "'dir' is
 * in use by another rebsim run" when another process holds a conflicting lock, or
 * when dir cannot be opened. On a file system without flock the run goes on unlocked (*fd set). */
int reb__dir_lock(const char *dir, int exclusive, int *fd);
void reb__dir_unlock(int fd);

/* 1 when name is a rebsim temporary (".x.tmp-<pid>-XXXXXX", 6 letters or digits) whose owner process
 * no longer exists (kill(pid, 0) says ESRCH; another user's live process counts as alive). */
int reb__tmp_owner_dead(const char *name);
/* Remove the temporaries of dead owners in dir (killed runs: SIGKILL, power loss); call it only
 * while holding dir's exclusive lock. Returns how many were removed; best effort, cannot fail. */
size_t reb__tmp_sweep(const char *dir);

/* Write n bytes to path atomically (temporary, fsync, link) only if path does not exist yet: link(2)
 * never replaces, so of several processes creating it at once exactly one writes it. REB_OK with
 * *created = 1 (written) or 0 (it existed: nothing written), REB_EIO, REB_ENOMEM. */
int reb__file_write_new(const char *path, const void *data, size_t n, int *created);

/* write(2) all n bytes (retrying short writes); REB_EIO naming path. */
int reb__write_all(int fd, const void *data, size_t n, const char *path);

/* Start the kernel's writeback of fd's dirty pages now, without waiting (Linux sync_file_range
 * SYNC_FILE_RANGE_WRITE; elsewhere nothing). For large outputs that are fsynced at commit: the
 * writeback then overlaps the rest of the run instead of all happening in the final fsync (and,
 * on ext4, in the journal commit of the next small file's fsync). Never fails: errors are what the
 * commit's fsync reports. */
void reb__writeback_start(int fd);
/* The same for a file by name (opened read-only for it); nothing when it cannot be opened. */
void reb__writeback_path(const char *path);

/* Direct writes of large arrays into a file another library manages (results.h5: HDF5 allocates
 * the datasets, their bytes are written here). The page cache is bypassed (Linux O_DIRECT): on this
 * project's VMs copying 1 GB into fresh page-cache pages costs the writing thread 1.5-2 s of CPU;
 * direct writes of the same bytes cost little CPU and about 0.7 s of the disk's time, which a
 * writer thread spends while the caller goes on: each array is copied into a ring of
 * REB__DIRECT_SLOTS x REB__DIRECT_CHUNK bytes (3 x 8 MiB, huge pages, faulted in by the writer
 * thread when it starts: at reb__direct_prepare, else at the first direct write), and the caller
 * waits only when the ring is full; an idle writer fdatasyncs what it wrote
 * (4 MiB or more), so that the commit's fsync is short. Functions returning int give 0 or an
 * errno (no message set: the caller names the file). */
#define REB__DIRECT_ALIGN ((size_t)4096)
#define REB__DIRECT_CHUNK ((size_t)8 << 20)
typedef struct reb__direct reb__direct;
/* The file path opened twice: with O_DIRECT and normally (for the unaligned bytes). An errno when
 * either open fails (EINVAL: no O_DIRECT on this system or file system), *out NULL. */
int reb__direct_create(reb__direct **out, const char *path);
/* Queue the n bytes of data for file offset off: whole aligned blocks (when off is aligned) through
 * the ring and the writer thread, the rest written through the page cache before returning. data
 * may be reused on return. A file system that refuses a direct write with EINVAL gets that and
 * every later block through the page cache: the same bytes. An earlier failure is returned
 * again (and nothing written). */
int reb__direct_pwrite(reb__direct *d, const void *data, size_t n, off_t off);
/* Start the writer thread now, so that it makes the ring while the caller computes (the caller
 * expects large arrays). Nothing when it cannot start: the first write tries again. */
void reb__direct_prepare(reb__direct *d);
/* Wait until every queued block is written; the first failure's errno, or 0. NULL: 0. */
int reb__direct_drain(reb__direct *d);
/* 1 while blocks still go out with O_DIRECT (0 after a refusal). */
int reb__direct_uses_odirect(reb__direct *d);
/* Tests only, before the first write: the ring's slots `bytes` (< REB__DIRECT_ALIGN) off their
 * alignment, so that the kernel refuses direct writes from them (EINVAL) and the fallback runs. */
void reb__direct_test_skew(reb__direct *d, size_t bytes);
/* Write what is queued, stop the thread, close both descriptors, free d (NULL accepted); the
 * first failure's errno (a write or a close), or 0. */
int reb__direct_destroy(reb__direct *d);

/* fsync(fd) then close(fd); REB_EIO naming path on failure (fd is closed in every case). */
int reb__fsync_close(int fd, const char *path);

/* fsync an already closed file by path (for files written by libraries that take a name). */
int reb__fsync_path(const char *path);

/* rename(tmp, final) and fsync final's folder; REB_EIO naming both on failure. */
int reb__publish(const char *tmp, const char *final_path);

/* Host-independent little-endian conversions. */
float reb__le_f32(const unsigned char *p);
double reb__le_f64(const unsigned char *p);
void reb__put_le_f32(unsigned char *p, float v);

/* Sampling rate of a file: file_fs (0 = the file states none) checked against opt_fs (0 = not
 * given). REB_EINVAL when neither is known or they disagree by more than 1e-6 relative. */
int reb__resolve_fs(const char *path, double file_fs, double opt_fs, double *fs);

/* The cut region of opt in samples for a channel of total samples at fs: first index and count.
 * REB_ERANGE when the region lies beyond the data, REB_EINVAL when it is shorter than a sample. */
int reb__cut_range(const char *path, const reb_read_options *opt, double fs, size_t total, size_t *i0,
                   size_t *count);

/* Both of the above, then allocate *y for the *count samples of the region (REB_ENOMEM). */
int reb__region(const char *path, const reb_read_options *opt, double file_fs, size_t total, double *fs_hz,
                size_t *i0, size_t *count, double **y);

/* What a reading helper found besides the samples: first = index in the file of the first sample
 * returned; channels = how many channels opt->channel chose from (reb_signal_read_channels). */
typedef struct {
    size_t first;
    size_t channels;
} reb__read_info;

/* Reading helpers, one per file kind: the selected channel, already cut (opt's region), at the rate
 * *fs_hz (resolved with reb__resolve_fs), and *info.
 * Text checks non-finite samples itself (naming the line); the others leave that to the caller. */
int reb__read_sndfile(const char *path, const reb_read_options *opt, double **x, size_t *n, double *fs_hz,
                      reb__read_info *info);
int reb__read_text(const char *path, const reb_read_options *opt, double **x, size_t *n, double *fs_hz,
                   reb__read_info *info);
int reb__read_npy(const char *path, const reb_read_options *opt, double **x, size_t *n, double *fs_hz,
                  reb__read_info *info);
int reb__read_mat(const char *path, const reb_read_options *opt, double **x, size_t *n, double *fs_hz,
                  reb__read_info *info);

/* Check a time column t[r * stride], r < n (n >= 2): finite, strictly increasing, a mean step that is
 * a normal number with a finite reciprocal (BAD_STEP otherwise: a subnormal step such as 1e-310 s),
 * every step equal to the mean step within 1e-6 relative. Returns REB__TIME_OK with *fs_hz = 1 / mean
 * step, or the failure with *bad = the offending row (for NOT_UNIFORM *fs_hz is still set). */
enum { REB__TIME_OK = 0, REB__TIME_NOT_FINITE, REB__TIME_NOT_INCREASING, REB__TIME_NOT_UNIFORM, REB__TIME_BAD_STEP };
int reb__uniform_time(const double *t, size_t n, size_t stride, size_t *bad, double *fs_hz);

/* Keep only x[i0 .. i0 + count) of the n samples (in place, shrinking the allocation). */
void reb__cut_apply(double **x, size_t *n, size_t i0, size_t count);

/* reb_table_read, also returning the 1-based file line of every data row (*line_of_row, n_rows
 * entries, caller frees; may be NULL to skip). want (NULL = every column): only the column of
 * that header name (case-insensitive) is parsed and returned (n_cols 1, its name); REB_ENODATA
 * when the table has no such column or no header. */
int reb__table_read_lines(reb_table *out, const char *path, size_t **line_of_row, const char *want);

/* Write the n_rows x n_cols column-major double matrix `name` and the scalar fs_hz to a MAT v5 file
 * at path (overwritten). */
int reb__mat_write(const char *path, const char *name, const double *colmajor, size_t n_rows, size_t n_cols,
                   double fs_hz);

/* The structure of a MATLAB file, checked before libmatio reads it (mat_check.c): every element
 * inside its parent and the file, compressed elements inflated (streaming) and checked the same
 * way, array sizes against the bytes that hold them. f is open on the file (rewound on return).
 * Returns REB_OK with *info filled, REB_EFORMAT (one line: what, which variable, at which byte),
 * REB_ENODATA (empty file), REB_EIO, REB_ENOMEM. */
typedef struct {
    int version;   /* 4, 5, or 73 (HDF5: only its signature is checked) */
    uint64_t size; /* file size in bytes */
} reb__mat_file;
int reb__mat_check(FILE *f, const char *path, reb__mat_file *info);
/* The most bytes one array of the file may need once converted to doubles: 8 x 1032 (deflate's
 * limit) x the file size, plus 4 KiB. The reader refuses a variable claiming more. */
uint64_t reb__mat_alloc_cap(const reb__mat_file *info);

/* Install the matio log handler once (messages go to a thread-local buffer). take_message returns
 * ": <last matio message>" ready to append, or "" if none, and clears it. */
void reb__matio_init(void);
const char *reb__matio_take_message(void);

/* CSV text through a buffer: values formatted with reb_format_double, each followed by sep, written
 * to fp in blocks. err: the errno of the first failed fwrite (0 while none); after a failure
 * nothing more is written. */
typedef struct {
    FILE *fp;
    size_t used;
    int err;
    char b[16384];
} reb__csvbuf;
void reb__csv_put(reb__csvbuf *c, double v, char sep);
/* Write what is buffered; returns err. */
int reb__csv_flush(reb__csvbuf *c);

#endif
