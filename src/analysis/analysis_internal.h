/* Private helpers shared by the analysis modules (spectrum, envelope, marker, order). Not installed.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_ANALYSIS_INTERNAL_H
#define REB_ANALYSIS_INTERNAL_H

#include <stddef.h>
#include <fftw3.h>

#include "analysis/rfft_internal.h"
#include "rebsim/envelope.h"
#include "rebsim/marker.h"
#include "rebsim/order.h"

#define REB__PI 3.14159265358979323846

/* REB_OK when every x[i] is finite, else REB_EINVAL with "<what> sample <i> is NaN/infinite". */
int reb__check_finite(const double *x, size_t n, const char *what);
/* The same for x[j0 .. j1 - 1], naming the sample by its index in x. */
int reb__check_finite_range(const double *x, size_t j0, size_t j1, const char *what);

/* REB_OK when t[0] < t[1] < ... (and all finite), else REB_EINVAL naming the first bad index. */
int reb__check_increasing(const double *t, size_t n, const char *what);

/* Median of x[n] computed in the scratch buffer tmp[n] (x is left unchanged). n >= 1. */
double reb__median(const double *x, size_t n, double *tmp);

/* amp[n/2+1] (and re, im when not NULL) = one-sided scaling of spectrum.h applied to the
 * unnormalised r2c output X[n/2+1] (read only; not const: ISO C forbids the array-pointer
 * conversion) of n windowed samples whose window sums to sum_w. */
void reb__onesided_amp(fftw_complex *X, size_t n, double sum_w, double *amp, double *re,
                       double *im);

/* ---- zero-phase filtering in passes (envelope.c) ---- */

/* Sections of a Butterworth filter of order <= 16: the states of one pass. */
#define REB__FSEC 9
typedef struct {
    double z[REB__FSEC][2];
} reb__fstate;

/* Record block of the checkpoints, and the record length from which a pass runs on two threads. */
#define REB__FBLK ((size_t)65536)
/* Blocks of REB__FBLK samples in a record of n (the last one shorter). */
static inline size_t reb__nblocks(size_t n) { return (n + REB__FBLK - 1) / REB__FBLK; }
#define REB__FPIPE_MIN ((size_t)1 << 17)

/* Checkpoints of one filtfilt over a record of n samples: blocks of blk samples (the last one
 * shorter), fwd[b] = the states entering block b in the forward pass, bwd[b] those entering it
 * from its end in the backward pass; both [ceil(n / blk)], owned by the caller. */
typedef struct {
    size_t blk;
    reb__fstate *fwd, *bwd;
} reb__ckpt;

/* The filtfilt of reb_filter_filtfilt, x[n] into y[n] (x == y allowed), on up to `threads` threads, storing the
 * checkpoints when ck is not NULL. A record of 2^17 samples or more (with checkpoint blocks that
 * divide 2^16) runs in segments of 2^16 samples, each started from states warmed up on the samples
 * before it (envelope.c, "segmented passes": the states then differ from one recursion over the
 * whole record by less than 1e-28 of their size, so the outputs by rounding), up to REB__LANES
 * segments per work item side by side in lanes (reb__filter_set_lanes); otherwise as one
 * recursion, its sections split over two threads when threads >= 2 and there are 4 sections or
 * more. Either way the result is the same bits at any thread count and any lane count. */
int reb__filtfilt_run(reb_filter *f, const double *x, double *y, size_t n, unsigned threads,
                      const reb__ckpt *ck);

/* The filtfilt output of block b alone, from its input u[len] (in place) and the checkpoints of a
 * reb__filtfilt_run over the same input: bit for bit what that run wrote there. Thread-safe (f is
 * only read). */
void reb__filtfilt_block(const reb_filter *f, const reb__ckpt *ck, size_t b, double *u, size_t len);

/* Independent spans filtered side by side ("lanes", envelope.c): up to REB__LANES of them at once. */
#define REB__LANES 4

/* reb__filtfilt_block on blocks b .. b + lanes - 1 at once, all of len samples, block b + l in u[l]
 * (in place; 1 <= lanes <= REB__LANES): every block bit for bit what reb__filtfilt_block gives. */
void reb__filtfilt_blocks(const reb_filter *f, const reb__ckpt *ck, size_t b, double *const *u, size_t len,
                          int lanes);

/* Sections s0 .. s1 - 1 of the cascade (the states z[s0 .. s1 - 1]) run over one span: in[len] into
 * out[len] (in == out allowed), backward from the last sample when backward != 0. Tests: the
 * reference of the lanes. */
void reb__filter_span(const reb_filter *f, double (*z)[2], const double *in, double *out, size_t len, int backward);

/* The same over lanes 0 .. lanes - 1 (1 <= lanes <= REB__LANES), lane l with its states z[l], input
 * in[l] and output out[l] (in[l] == out[l] allowed), every lane len samples: each lane bit for bit
 * (outputs and final states) what reb__filter_span does on it alone. */
void reb__filter_span_lanes(const reb_filter *f, double (*const *z)[2], const double *const *in, double *const *out,
                            size_t len, int backward, int lanes);

/* Tests: on = 0 runs every record as one recursion (the reference of the segmented passes); on = 1
 * restores the segments (when the filter has them: a record length of 2^17 or more planned). */
void reb__filter_set_segments(reb_filter *f, int on);

/* Tests and benchmarks: at most `lanes` (clamped to 1 .. REB__LANES; default REB__LANES) segments
 * of a segmented pass side by side; 1 = each segment alone (the reference of the lanes). The
 * result is the same bits at any value. */
void reb__filter_set_lanes(reb_filter *f, int lanes);

/* Use an even (mirror) end extension, x[-i] = x[i], in reb_filter_filtfilt instead of the odd one:
 * for the envelope low-pass, whose input is a non-negative level (envelope.h). */
void reb__filter_set_even(reb_filter *f);

/* w_i of the DFT-even window of reb_window_fill (1 for REB_WINDOW_NONE). */
double reb__window_value(reb_window kind, size_t i, size_t n);

/* Multiply buf[n] by the window (parallel over blocks of REB__FBLK) and return its coherent sum,
 * added block by block in order (the same value at any thread count); part[ceil(n / REB__FBLK)]
 * is scratch. n for REB_WINDOW_NONE (buf untouched). */
double reb__window_apply(reb_window kind, double *buf, size_t n, double *part, unsigned threads);

/* ---- the envelope chain on a record produced block by block (envelope.c) ---- */

/* A record of n samples made on demand: fill(ctx, j0, len, out, worker) writes samples j0 .. j0 +
 * len - 1 into out (REB_OK or a negative code with the message set). Called from several workers
 * at once (distinct worker numbers); the values may depend only on the sample index. */
typedef struct {
    int (*fill)(void *ctx, size_t j0, size_t len, double *out, unsigned worker);
    void *ctx;
} reb__source;

/* Called with the record as filled (before the band selection) and with the envelope (low-passed,
 * mean removed, before the window and its spectrum), n samples in the work buffer; either may be
 * NULL. A negative return aborts the run with that code. */
typedef struct {
    int (*on_input)(void *ctx, const double *x, size_t n);
    int (*on_envelope)(void *ctx, const double *env, size_t n);
    void *ctx;
} reb__env_hooks;

typedef struct reb__envchain reb__envchain;

/* The chain of envelope.h for records of cfg->n samples, for up to `threads` workers. keep[n]
 * (the caller's, NULL = none): the band-selected record is copied there before its transform, and
 * |x + j h| reads x from it instead of filling and filtering the record a second time (the
 * resampling of an angle record, the high-pass), for records whose copy the caller can afford;
 * its contents are overwritten by every run, and the chain then needs no scratch blocks of its
 * own. Returns the codes of reb_envelope_create. */
int reb__envchain_create(reb__envchain **out, const reb_envelope_config *cfg, unsigned threads, double *keep);
void reb__envchain_destroy(reb__envchain *e);
size_t reb__envchain_n(const reb__envchain *e);
/* The chain's transform of n (for other spectra of the same length in the same buffer). */
reb__rfft *reb__envchain_rfft(reb__envchain *e);
/* Steps 1-4 of envelope.h on the record of src, in buf[reb__rfft_buflen(n)] (caller's work
 * buffer, overwritten); amp[n/2 + 1] (may be NULL: no spectrum) its envelope spectrum. The record
 * is filled twice (the second time block by block, to form |x + j h| without a copy of x), unless
 * a keep buffer was given to reb__envchain_create. The same bits at any thread count, and with or
 * without a keep buffer. Returns REB_OK, REB_EINVAL (a NaN/infinite input sample, an
 * envelope overflow), or the codes of src->fill and of the hooks. */
int reb__envchain_run(reb__envchain *e, const reb__source *src, double *buf, double *amp, unsigned threads,
                      const reb__env_hooks *hooks);

/* ---- phase markers on several threads (marker.c) ----
 * The record is cut into blocks of REB__FBLK samples; each block's work depends only on its samples
 * and on values carried into it, and partial sums are added in block order: the same bits at any
 * thread count, and those of the public one-thread functions of marker.h. */

/* reb_markers_from_array's markers in *t_s (malloc'ed, *n_out of them; NULL on error). Codes as
 * reb_markers_from_array, REB_ENOMEM. */
int reb__markers_from_array_mt(const double *marker, size_t n, double fs_hz, unsigned threads, double **t_s,
                               size_t *n_out);

/* One serial pass over speed_hz[n] for the reconstructions of cfg[n_cfg] (n_cfg <= 2, e.g. shaft and
 * bearing rate): the configurations and the speed checked (finite, >= 0: REB_EINVAL naming the
 * first bad sample, as reb_markers_reconstruct), *sum_hz = the sum of the speed from sample 0 on,
 * and phi0[k * (nb + 1) + b] = the cycle count of cfg[k] entering block b (b < nb = ceil(n /
 * REB__FBLK)), phi0[k * (nb + 1) + nb] the last one: the recurrence of reb_markers_reconstruct, so
 * that the blocks can then be scanned independently. Only this add chain is serial. */
int reb__speed_scan(const double *speed_hz, size_t n, const reb_recon_config *cfg, size_t n_cfg, double *phi0,
                    double *sum_hz);

/* reb_markers_reconstruct's markers (bit for bit) in *t_s (malloc'ed, *n_out; NULL on error), from
 * a speed checked by reb__speed_scan and the cycle counts phi0[nb + 1] it gave for cfg; wave[n] may
 * be NULL. The zero-crossing scan runs block by block, each from the exact cycle count entering it
 * (a crossing belongs to the block of the sample where s becomes >= 0, its predecessor's sine taken
 * from the entering count), the blocks' markers concatenated in order. Codes as
 * reb_markers_reconstruct (REB_ENODATA: none), REB_ENOMEM. */
int reb__markers_reconstruct_mt(const reb_recon_config *cfg, const double *speed_hz, size_t n, const double *phi0,
                                double *wave, unsigned threads, double **t_s, size_t *n_out);

/* reb_markers_compare on up to `threads` threads (the speed errors block by block; the same
 * results). Allocates a block table when threads > 1; codes as reb_markers_compare, REB_ENOMEM. */
int reb__markers_compare_mt(const double *t_s, size_t m, double order, const double *true_hz, size_t n,
                            double fs_hz, const double *ref_s, size_t n_ref, unsigned threads, reb_marker_compare *out);

/* ---- cepstral pre-whitening (prewhiten.c) ---- */

/* The record in buf[reb__rfft_buflen(n)] (n = reb__rfft_n(t)) whitened in place: prewhiten.h's y.
 * Returns REB_OK or REB_ENODATA (a constant record). */
int reb__prewhiten_buf(reb__rfft *t, double *buf, unsigned threads);

/* ---- order tracking (order.c) ---- */

/* 1 when v >= 1 has no prime factor above 7; the largest such value <= v (v >= 1). */
int reb__smooth7(size_t v);
size_t reb__smooth7_below(size_t v);

/* A time signal as doubles or as float32 samples (one of the two pointers set), n samples. */
typedef struct {
    const double *x;
    const float *xf;
} reb__samples;

/* reb_welch_execute of a double or float32 signal (a float32 segment is converted first). */
int reb__welch_samples(reb_welch *w, const reb__samples *src, size_t n, double *out, size_t *n_segments);

/* The resampler for up to `threads` workers (a spline window of scratch each); as the public
 * reb_resampler_create otherwise. scratch: reb__resampler_scratch_len(threads) doubles of the
 * caller's (a pipeline's, reused by the resamplers of its marker sets; NULL = its own). */
int reb__resampler_create(reb_resampler **out, const reb_resample_config *cfg, size_t n, const double *t_s,
                          size_t m, unsigned threads, double *scratch);
size_t reb__resampler_scratch_len(unsigned threads);
/* With an anti-alias filter: filter the whole signal into the resampler's copy (must precede fill). */
int reb__resampler_prepare(reb_resampler *r, const reb__samples *src, unsigned threads);
/* Angle samples j0 .. j0 + len - 1 of the signal src into out (as reb_resampler_execute gives
 * them, bit for bit). Thread-safe for distinct workers. Returns REB_OK. */
int reb__resampler_fill(const reb_resampler *r, const reb__samples *src, size_t j0, size_t len, double *out,
                        unsigned worker);
/* A reb__source over a resampler: ctx points to {const reb_resampler *; reb__samples}. */
int reb__resampler_source_fill(void *ctx, size_t j0, size_t len, double *out, unsigned worker);
/* The envelope configuration of an order analysis of len angle samples: the cut-offs in shaft
 * orders, the rate in samples per revolution (*spr). REB_EINVAL for a shaft speed not > 0. */
int reb__order_envelope_config(const reb_order_config *cfg, size_t len, reb_envelope_config *ec, double *spr);

#endif
