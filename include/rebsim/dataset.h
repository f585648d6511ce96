/* rebsim: labelled synthetic bearing-fault datasets at scale (docs/dataset.md).
 *
 * A JSON spec names the base pulse(s), the classes (healthy, outer, inner, ball, ball2, cage) with
 * their example counts and, for every generator parameter, a fixed value, a grid or a
 * distribution. Example i (0-based, classes in spec order) is drawn from its own seed
 *     seed_i = splitmix64(master_seed ^ splitmix64(i)),
 * so any example can be regenerated alone, and the output does not depend on how many threads,
 * shards or MPI ranks produced it.
 *
 * Output folder OUT:
 *   spec.json           canonical copy of the spec (identity check for resume)
 *   data-CCCCCC.h5      chunk C: examples [C*M, min((C+1)*M, n)), M = chunk_examples; written to a
 *                       temporary ".data-CCCCCC.h5.tmp-PID-hdf5ds" and renamed, so a chunk file that exists
 *                       is complete; HDF5 layout in docs/dataset.md
 *   index.h5            HDF5 virtual datasets joining every chunk file (written with the manifest)
 *   SHA256SUMS          SHA-256 of spec.json, every chunk, index.h5 and manifest.csv (sha256sum -c)
 *   manifest.csv        one row per example: parameters, file, row and checksum (written when every
 *                       chunk exists, after index.h5 and SHA256SUMS)
 * Checksum of an example: FNV-1a 64 over the little-endian bytes of its float32 samples.
 *
 * Run-to-failure specs ("run_to_failure" instead of "classes") give one long streamed signal whose
 * fault severity grows by a law, written to OUT/run.h5 and OUT/windows.csv.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_DATASET_H
#define REBSIM_DATASET_H

#include <stddef.h>
#include <stdint.h>

#include "rebsim/impacts.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Fault of a class: REB_DS_HEALTHY or a reb_fault_kind value (bearing.h). */
#define REB_DS_HEALTHY (-1)

/* Every resolved parameter of one example. Enumerations hold the generator's enum values:
 * speed_kind reb_speed_kind (constant, sine, ramp, random), pulse_mode reb_pulse_mode,
 * amp_mode reb_amp_mode. */
typedef struct {
    uint64_t example;       /* global index, 0-based */
    uint64_t seed;          /* seed_i above */
    size_t class_index;     /* index into the spec's classes */
    int fault;              /* REB_DS_HEALTHY or reb_fault_kind */
    double fs_hz;           /* sampling rate in Hz */
    double duration_s;      /* length in s */
    int speed_kind;         /* profile family */
    double shaft_hz;        /* nominal/mean/ramp-start shaft speed in Hz */
    double fm_amp_hz;       /* sine: FM amplitude in Hz */
    double fm_rate_hz;      /* sine: FM rate in Hz */
    double fm_phase_rad;    /* sine: FM phase in rad */
    double end_hz;          /* ramp: final speed in Hz (the ramp spans the whole example) */
    double random_spread_hz; /* random: speed stays within shaft_hz +/- spread */
    double random_bw_hz;    /* random: bandwidth of the fluctuation in Hz */
    double order;           /* fault order (impacts per revolution); from the bearing unless given */
    double jitter;          /* relative interval jitter */
    double start_phase;     /* fraction of an interval before the first impact */
    double snr_db;          /* noise: SNR in dB relative to the unscaled clean signal; NAN = none */
    double severity;        /* fault amplitude: the clean signal is multiplied by it */
    double amp_scatter;     /* random per-impact amplitude scatter */
    double load_zone_depth; /* inner-race load-zone modulation depth, 0..1 */
    size_t pulse_index;     /* which base pulse of the spec */
    int pulse_mode;         /* paper / overlap */
    int amp_mode;           /* frf / none */
    size_t n_samples;       /* round(duration_s * fs_hz) */
    double background_gain; /* gain on the spec's background recording (0 without one) */
    size_t background_offset; /* first sample of the recording used (it repeats when shorter) */
} reb_ds_params;

typedef struct reb_dataset_spec reb_dataset_spec;

/* Parse a spec from JSON text. base_dir: folder against which relative pulse file names are
 * resolved (NULL = current folder). Nothing is read except the text itself (pulse files are opened
 * by reb_ds_generator_create). Returns REB_OK, REB_EINVAL with a one-line message naming the key
 * ("spec: classes[2].examples: must be > 0"; unknown keys, empty grids, impossible distributions
 * and values outside a parameter's range are errors), REB_EFORMAT (not JSON: line and column),
 * REB_ENOMEM. */
int reb_dataset_spec_parse(reb_dataset_spec **out, const char *json_text, const char *base_dir);
/* Read and parse the spec file path (relative pulse files resolved against its folder).
 * Also REB_EIO when path cannot be read. */
int reb_dataset_spec_load(reb_dataset_spec **out, const char *path);
void reb_dataset_spec_destroy(reb_dataset_spec *spec);

/* Total number of examples (0 for a run-to-failure spec). */
size_t reb_dataset_spec_count(const reb_dataset_spec *spec);
/* Examples per chunk file, >= 1. */
size_t reb_dataset_spec_chunk(const reb_dataset_spec *spec);
/* Number of chunk files: ceil(count / chunk). */
size_t reb_dataset_spec_n_chunks(const reb_dataset_spec *spec);
size_t reb_dataset_spec_n_classes(const reb_dataset_spec *spec);
/* Name of class i (static for the spec's life), NULL when out of range. */
const char *reb_dataset_spec_class_name(const reb_dataset_spec *spec, size_t i);
/* 1 for a run-to-failure spec. */
int reb_dataset_spec_is_rtf(const reb_dataset_spec *spec);
/* Canonical JSON text of the spec (sorted keys, compact); owned by the spec. */
const char *reb_dataset_spec_canonical(const reb_dataset_spec *spec);

/* splitmix64 finaliser (Steele, Lea, Flood 2014), and the seed of example i. */
uint64_t reb_splitmix64(uint64_t x);
uint64_t reb_dataset_example_seed(uint64_t master_seed, uint64_t i);
/* FNV-1a 64 over the little-endian IEEE bytes of x[n] (float32). */
uint64_t reb_dataset_checksum(const float *x, size_t n);

/* Resolve the parameters of example i (< count). Deterministic in (spec, i).
 * Returns REB_OK or REB_ERANGE (i out of range). */
int reb_dataset_example_params(const reb_dataset_spec *spec, size_t i, reb_ds_params *out);

/* One generated example. samples[n_samples] and impacts[n_impacts] are malloc'ed by
 * reb_ds_generate and owned by the caller: release with reb_ds_example_free. */
typedef struct {
    reb_ds_params p;
    float *samples;
    size_t n_samples;
    reb_impact *impacts;    /* ground truth (empty for the healthy class); amplitude includes severity */
    size_t n_impacts;
    uint64_t checksum;      /* reb_dataset_checksum(samples, n_samples) */
} reb_ds_example;

void reb_ds_example_free(reb_ds_example *ex);

/* Per-thread generator: a cache of base pulses per sampling rate (built-in ones computed with
 * reb_pulse_builtin, files read with reb_signal_read and resampled, each on first use at a rate;
 * at most 16 kept) and scratch buffers. One generator per thread; generators are independent.
 * spec must outlive the generator. Returns REB_OK or REB_ENOMEM. */
typedef struct reb_ds_generator reb_ds_generator;

int reb_ds_generator_create(reb_ds_generator **out, const reb_dataset_spec *spec);
void reb_ds_generator_destroy(reb_ds_generator *g);

/* Generate example i into ex (previous content is not freed). Signal: severity * clean +
 * background_gain * background + Gaussian noise of power P1 / 10^(snr_db/10), P1 the mean square
 * of the clean signal at severity 1; the healthy class keeps background and noise only (no
 * impacts). Unlike an execute function
 * this allocates ex's arrays: their sizes depend on the drawn parameters, and the caller (a
 * writer thread) keeps them after the generator moves on. Returns REB_OK, REB_ERANGE (i out of
 * range), REB_EINVAL (the generator rejected the parameters; message "example i: ..."), the
 * codes of reb_signal_read / reb_pulse_builtin for a pulse that cannot be loaded (message
 * "spec: pulses[k]: ..."), REB_ENOMEM, REB_EINTERNAL. */
int reb_ds_generate(reb_ds_generator *g, size_t i, reb_ds_example *ex);

/* manifest.csv: the header line (no newline), and one row for an example (no newline) into
 * buf[len]. Doubles printed with %.17g (exact round trip), checksum as 16 hex digits.
 * Returns the length written, or REB_ERANGE when buf is too small. */
const char *reb_dataset_manifest_header(void);
int reb_dataset_manifest_row(char *buf, size_t len, const reb_dataset_spec *spec,
                             const reb_ds_params *p, const char *file, size_t row,
                             size_t n_impacts, uint64_t checksum);

/* Progress callback: done examples of total in this run (resumed ones excluded). */
typedef void (*reb_ds_progress_fn)(void *user, size_t done, size_t total);

typedef struct {
    const char *out_dir;     /* output folder (created if missing; its parent must exist) */
    size_t threads;          /* worker threads, >= 1 */
    size_t shard_index;      /* this shard, 0-based, < shard_count */
    size_t shard_count;      /* >= 1; chunk c belongs to shard floor(c * shard_count / n_chunks) */
    int resume;              /* 0: OUT must hold no chunk files; 1: keep finished chunks, redo the rest */
    reb_ds_progress_fn progress; /* may be NULL; called from the calling thread */
    void *progress_user;
    reb_cancel_fn cancel;    /* may be NULL; polled by the calling thread at least every 0.2 s while it
                                waits for examples and before each chunk file: nonzero stops the run
                                with REB_ECANCELED (finished chunk files stay, see resume) */
    void *cancel_user;
} reb_dataset_run_config;

reb_dataset_run_config reb_dataset_run_config_default(const char *out_dir);

/* Generate this shard's chunks: workers generate (and compress), the calling thread writes the
 * HDF5 chunk files (HDF5 is used from one thread only). First the first example of every class is
 * validated and every pulse loaded, so such errors write nothing. OUT is locked for the run with a
 * shared advisory lock (flock): the shards of one dataset run together, an output set of another
 * command (exclusive) excludes them (REB_EIO "in use by another rebsim run"); when no other run
 * holds OUT, temporaries of dead runs are removed first. Writes OUT/spec.json with link(2), so of
 * two runs with different specs started together one writes it and the other gets REB_EINVAL (OUT
 * holds a different spec). With resume, stale temporaries of this shard are removed and
 * only missing chunk files are made. Returns REB_OK, REB_EINVAL (bad config, OUT has chunks of
 * this shard and resume is 0, spec differs), REB_EIO, REB_ENOMEM, REB_EINTERNAL (a worker thread
 * could not be started), REB_ECANCELED (cfg->cancel), the codes of reb_ds_generate.
 * *n_done_before (may be NULL) = examples of this shard already present. Not reentrant for the
 * same OUT and shard. Turns off HDF5's automatic error printing (process-wide). */
int reb_dataset_run(const reb_dataset_spec *spec, const reb_dataset_run_config *cfg,
                    size_t *n_done_before);

/* Shard of chunk c, and the chunk range [*c0, *c1) of shard k of n. */
void reb_dataset_shard_range(const reb_dataset_spec *spec, size_t k, size_t n, size_t *c0,
                             size_t *c1);

/* If every chunk file exists, write OUT/index.h5 and then OUT/manifest.csv atomically from their
 * tables and set *complete = 1; else *complete = 0 and nothing is written. Returns REB_OK, REB_EIO,
 * REB_EFORMAT, REB_ENOMEM. */
int reb_dataset_write_manifest(const reb_dataset_spec *spec, const char *out_dir, int *complete);

/* Write one example to a single-example HDF5 file at path (same layout as a chunk file), atomically
 * (temporary + rename). Returns REB_OK, REB_EIO, REB_ENOMEM, REB_EINTERNAL (zlib failed). */
int reb_dataset_write_example(const reb_dataset_spec *spec, const reb_ds_example *ex,
                              const char *path);

/* Read example i back from OUT: *x (n float32 samples, malloc'ed, caller frees) and its
 * parameters *p (may be NULL) and stored checksum *checksum (may be NULL). spec must be the spec
 * of OUT. Returns REB_OK, REB_ERANGE (i out of range), REB_EIO (chunk file missing or
 * unreadable), REB_EFORMAT, REB_ENOMEM. */
int reb_dataset_read_example(const reb_dataset_spec *spec, const char *out_dir, size_t i, float **x,
                             size_t *n, reb_ds_params *p, uint64_t *checksum);

/* Result of a verification. */
typedef struct {
    size_t expected;        /* examples the spec in OUT/spec.json asks for */
    size_t found;           /* examples found in chunk files */
    size_t bad_checksum;    /* examples whose samples do not match the stored checksum */
    size_t manifest_bad;    /* manifest rows missing or disagreeing with the chunk tables */
    size_t missing_chunks;  /* chunk files missing or unreadable */
    size_t files_bad;       /* files whose SHA-256 differs from OUT/SHA256SUMS, files it does not cover,
                               SHA256SUMS itself missing, WAVs not holding their example */
    size_t rows_bad;        /* chunk table rows whose label or parameters differ from what spec.json gives */
    long first_bad;         /* first bad example index, -1 if none */
    char detail[256];       /* one line describing the first problem ("" if none) */
} reb_dataset_verify_report;

/* Check every file of OUT: the SHA-256 of each file listed in OUT/SHA256SUMS (spec.json, every
 * chunk, index.h5, manifest.csv must be listed; a run to failure's run.h5 and windows.csv), every
 * example's samples against its table checksum, every table row's label and parameters against
 * what spec.json gives, every manifest.csv line against the row it must be (so a label changed in
 * the manifest, or one flipped byte anywhere, fails), every WAV of OUT/wav against its example.
 * Returns REB_OK when the folder could be examined (look at the report), REB_EIO (no
 * spec.json and no run.h5), REB_EINVAL (spec.json invalid), REB_ENOMEM. */
int reb_dataset_verify(const char *out_dir, reb_dataset_verify_report *rep);

/* Run-to-failure: stream the whole signal of an rtf spec to OUT/run.h5 and OUT/windows.csv
 * (temporary + rename), holding OUT's exclusive lock (REB_EIO when another run holds it).
 * progress(done_samples, total_samples); cancel (may be NULL) is polled every block: nonzero stops
 * with REB_ECANCELED and the temporary removed. Returns REB_OK, REB_EINVAL (not an rtf spec),
 * REB_EIO, REB_ENOMEM, REB_EINTERNAL (the generator gave fewer samples than planned),
 * REB_ECANCELED, generator errors. */
int reb_dataset_rtf_run(const reb_dataset_spec *spec, const char *out_dir,
                        reb_ds_progress_fn progress, void *user, reb_cancel_fn cancel, void *cancel_user);

/* Severity of an rtf spec at time t_s (law, onset, start/end levels, steps). */
double reb_dataset_rtf_severity(const reb_dataset_spec *spec, double t_s);

#ifdef __cplusplus
}
#endif
#endif
