/* rebsim: envelope analysis (Sec. 3.1.2 of Jablonski 2022) and the fault-line finder.
 *
 * Chain of reb_envelope_execute, for a record x[n] sampled at fs_hz:
 *  1. zero-phase Butterworth high-pass at hp_hz (default 2000 Hz), `order` (default 4) applied
 *     forward then backward (filtfilt): magnitude |H(f)|^2 = 1 / (1 + (hp_hz / f)^(2 order)),
 *     -6.02 dB at hp_hz, no phase shift. Optional upper edge bp_hi_hz turns it into a band-pass
 *     (the same zero-phase Butterworth low-pass at bp_hi_hz in series). 0 disables an edge.
 *  2. analytic signal z = x + j H{x} (Hilbert transform by FFT: the negative-frequency half of the
 *     spectrum set to zero, DC and Nyquist kept once); envelope e = |z| (REB_ENVELOPE_MAGNITUDE)
 *     or e = |z|^2 (REB_ENVELOPE_SQUARED). The FFT Hilbert transform treats the record as periodic.
 *  3. zero-phase Butterworth low-pass of e at lp_hz (default 500 Hz, order lp_order, forward-backward,
 *     with the even end extension described below); 0 disables it.
 *  4. mean removal (remove_mean = 1, default): the envelope's mean over the record is subtracted,
 *     so the envelope spectrum has no DC line and its amplitudes are the AC modulation only.
 * The envelope spectrum is the one-sided amplitude spectrum of e (include/rebsim/spectrum.h scaling:
 * an envelope component m cos(2 pi f t) on a bin gives m), full resolution fs_hz / n, optional window.
 * Example: x = (1 + m cos 2 pi fm t) sin 2 pi fc t with fc well inside the pass band gives lines of
 * m at fm (magnitude) or 2 m at fm and m^2/2 at 2 fm (squared).
 *
 * Filters: each Butterworth filter is designed from the analog prototype (poles on the unit circle,
 * p_k = exp(j pi (2k + N + 1) / (2N))), frequency-prewarped (Wc = 2 fs tan(pi fc / fs)), mapped to
 * the z plane with the bilinear transform s = 2 fs (1 - z^-1) / (1 + z^-1), and run as a cascade
 * of second-order sections (plus one first-order section for an odd order), direct form II
 * transposed. Forward-backward filtering starts on an odd (point-symmetric) extension of the record
 * at both ends (reflection about the end sample, min(n - 1, pad) samples, pad = 3 (order + 1) or
 * four periods of the cut-off, whichever is longer), with the filter states set to their steady
 * state for the first extended sample, so that the ends carry no start-up transient. The odd
 * extension continues a signal exactly only where it is locally linear: within about four cut-off
 * periods of each end a high-pass output is pulled towards 0 at the end sample (as in the usual
 * filtfilt); results are exact in the interior. The envelope low-pass of step 3 instead extends its
 * input by mirroring (e[-i] = e[i], same length, same steady-state start): the envelope is a
 * non-negative level that jumps at an impact, and a record that starts at an impact (every generated
 * signal) has a small first envelope sample, about which an odd extension would pin the low-passed
 * envelope (a dip to ~10 % of the level at t = 0). reb_filter_filtfilt itself always uses the odd
 * extension.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_ENVELOPE_H
#define REBSIM_ENVELOPE_H

#include <stddef.h>
#include "rebsim/spectrum.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- zero-phase Butterworth filter (also used by the order-tracking module) ---- */
typedef enum { REB_FILTER_LOWPASS = 0, REB_FILTER_HIGHPASS } reb_filter_kind;

typedef struct reb_filter reb_filter;

/* Design a Butterworth filter of `order` (1..16) with cut-off fc_hz (0 < fc_hz < fs_hz / 2) for
 * records of up to n_max samples (the work buffer is sized in create).
 * Returns REB_OK, REB_EINVAL (order, cut-off at or above Nyquist, n_max = 0), REB_ENOMEM. */
int reb_filter_create(reb_filter **out, reb_filter_kind kind, int order, double fc_hz, double fs_hz,
                      size_t n_max);
/* Zero-phase (forward-backward) filtering of x[n] into y[n] (n <= n_max; x == y allowed).
 * Returns REB_OK, REB_EINVAL (n = 0 or n > n_max). Does not allocate. */
int reb_filter_filtfilt(reb_filter *f, const double *x, double *y, size_t n);
/* Single forward pass (causal, with the filter's phase), zero initial state. Same codes. */
int reb_filter_forward(reb_filter *f, const double *x, double *y, size_t n);
/* |H(f_hz)| of one forward pass (for tests and docs). */
double reb_filter_gain(const reb_filter *f, double f_hz);
void reb_filter_destroy(reb_filter *f);

/* ---- envelope ---- */
typedef enum { REB_ENVELOPE_MAGNITUDE = 0, REB_ENVELOPE_SQUARED } reb_envelope_kind;

typedef struct {
    size_t n;          /* record length in samples (>= 4) */
    double fs_hz;      /* sample rate in Hz (> 0) */
    double hp_hz;      /* high-pass cut-off in Hz, 0 = none, else 0 < hp_hz < fs_hz/2; default 2000 */
    double bp_hi_hz;   /* upper band edge in Hz (band-pass), 0 = none, else hp_hz < bp_hi_hz < fs_hz/2; default 0 */
    int order;         /* Butterworth order of the signal filters per pass, 1..16; default 4 */
    double lp_hz;      /* envelope low-pass cut-off in Hz, 0 = none, else < fs_hz/2; default 500 */
    int lp_order;      /* order of the envelope low-pass per pass, 1..16; default 4 */
    reb_envelope_kind kind;  /* default REB_ENVELOPE_MAGNITUDE */
    int remove_mean;   /* 1 = subtract the envelope mean (default), 0 = keep it */
    reb_window window; /* window of the envelope spectrum; default REB_WINDOW_NONE */
} reb_envelope_config;

/* The paper's settings for n samples at fs_hz: 2000 Hz high-pass, 500 Hz envelope low-pass, order 4. */
reb_envelope_config reb_envelope_config_default(size_t n, double fs_hz);

typedef struct reb_envelope reb_envelope;

/* Returns REB_OK, REB_EINVAL (a field out of range: cut-off at or above Nyquist, negative, band
 * edges not increasing, n < 4), REB_ENOMEM, REB_EINTERNAL (FFTW). */
int reb_envelope_create(reb_envelope **out, const reb_envelope_config *cfg);

/* env[n] = envelope of x[n] (steps 1-4 above). x is not modified; env owned by the caller.
 * Returns REB_OK or REB_EINVAL (NaN/infinite sample, or an envelope beyond the double range: |x| of
 * order 1e154 and more). Does not allocate. */
int reb_envelope_execute(reb_envelope *e, const double *x, double *env);

/* Envelope and its spectrum: env[n] (may be NULL: the envelope is then not returned) and
 * amp[reb_spectrum_len(n)], bin k at k fs_hz / n. Same codes. Does not allocate.
 * Memory: the object holds one record-length buffer (8 n bytes): the band-selected signal is
 * transformed in place into its Hilbert transform, and each block of it is then recomputed from x
 * and the filters' stored states to form the envelope in the same buffer, where its spectrum is
 * taken too (the window is computed per sample, not stored). */
int reb_envelope_spectrum(reb_envelope *e, const double *x, double *env, double *amp);

double reb_envelope_df_hz(const reb_envelope *e);
void reb_envelope_destroy(reb_envelope *e);

/* ---- line finder: fault frequencies and their harmonics in a one-sided amplitude spectrum ---- */
typedef struct {
    double f_nominal;   /* expected position h * f_fault (unit of the axis: Hz or order) */
    unsigned harmonic;  /* h = 1, 2, ... */
    size_t bin;         /* bin of the local maximum */
    double f_peak;      /* bin position of the local maximum: bin * df */
    double f_interp;    /* refined by a parabola through log-amplitudes of bin-1, bin, bin+1 */
    double amplitude;   /* amp[bin] */
    double median;      /* median of amp over the prominence band */
    double prominence;  /* amplitude / median (0 when the median is 0) */
} reb_line;

typedef struct {
    unsigned harmonics; /* harmonics 1..harmonics of each fault frequency; default 3 */
    double tol_rel;     /* search half-width = max(tol_rel * h f, tol_bins * df); default 0.01 */
    double tol_bins;    /* minimum search half-width in bins; default 1 */
    double band_rel;    /* prominence band: h f +/- band_rel * f (f = the fundamental); default 0.5,
                           i.e. the 0.5..1.5 f band for the fundamental */
} reb_line_config;

reb_line_config reb_line_config_default(void);

/* For each fault frequency fault[j] (j < n_fault, > 0, same unit as df) and h = 1..harmonics,
 * find the largest bin within the search half-width of h fault[j] and describe it in
 * lines[j * harmonics + h - 1] (caller array of n_fault * harmonics entries). A harmonic beyond the
 * last bin gets amplitude 0 and bin = n_bins. Returns REB_OK, REB_EINVAL (df <= 0, a fault
 * frequency <= 0 or NaN, harmonics = 0, tol or band negative), REB_ENOMEM (scratch for the median). */
int reb_lines_find(const double *amp, size_t n_bins, double df, const double *fault, size_t n_fault,
                   const reb_line_config *cfg, reb_line *lines);

/* Largest bin of amp with lo <= k df <= hi: *bin and (optional) *value. REB_ENODATA when no bin
 * lies in [lo, hi], REB_EINVAL for lo > hi or df <= 0. */
int reb_spectrum_peak(const double *amp, size_t n_bins, double df, double lo, double hi,
                      size_t *bin, double *value);

#ifdef __cplusplus
}
#endif
#endif
