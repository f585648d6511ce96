/* rebsim: band selection for envelope analysis - the fast kurtogram (Antoni 2007) and the
 * short-time Fourier transform spectral kurtosis (Antoni 2006).
 *
 * A local bearing fault excites structural resonances with a train of impacts: inside the band
 * of such a resonance the signal is impulsive, elsewhere it is dominated by stationary noise and
 * discrete components. The spectral kurtosis measures that impulsiveness per frequency band; the
 * band where it is largest is the band to demodulate (docs/diagnose.md).
 *
 * ---- Fast kurtogram (J. Antoni, "Fast computation of the kurtogram for the detection of
 * transient faults", Mech. Syst. Signal Process. 21 (2007) 108-124) ----
 * The analytic signal z = x + j H{x} of the record x[n] (sampled at fs_hz, mean removed; Hilbert
 * transform by FFT) is split by a tree of quasi-analytic filters:
 *  - a "dyadic" node at depth d (d = 0 .. levels) holds the complex envelope of one band of
 *    width fs_hz / 2^(d+1) at the rate fs_hz / 2^d; its two children (depth d + 1) are
 *      c_lo[m] = (h0 * s)[2m + 1],          c_hi[m] = (-1)^m (h1 * s)[2m + 1]
 *    (filter, keep every second sample; the (-1)^m shift brings the upper half-band, folded to
 *    negative frequencies by the decimation, back to [0, 1/2) of the new rate);
 *  - every dyadic node of depth d <= levels - 2 is also split into three bands of width
 *    fs_hz / (3 2^(d+1)) at the rate fs_hz / (3 2^d):  c_k[m] = (t_k * s)[3m + 2], k = 0, 1, 2.
 * (paper Sec. 3, Fig. 3: the 1/3-binary tree). The filters (paper Sec. 3.2, Eqs. 11-13):
 *    h0[i] = p[i] exp(j 2 pi i / 8),  h1[i] = p[i] exp(j 2 pi 3 i / 8),              i = 0..16
 *    t_k[i] = q[i] exp(j 2 pi i (1/12 + k/6)),                                        i = 0..24
 * with p a 17-tap and q a 25-tap linear-phase low-pass prototype, Hamming-windowed sinc of
 * cut-off (-6 dB) 0.2 and 0.4/3 cycles per sample, scaled to unit gain at DC (MATLAB
 * fir1(16, 0.4), fir1(24, 0.4 * 2/3); scipy.signal.firwin(17, 0.4), firwin(25, 0.8/3)): h0 passes
 * [0, 1/4), h1 [1/4, 1/2), t_k [k/6, (k+1)/6) of the node's normalised band, each crossing its
 * neighbour near -6 dB ("a short filter is just good enough", Antoni). Filtering starts from
 * zero state; x[i < 0] = 0.
 * Each band's spectral kurtosis (paper Eq. 5, the kurtosis of the complex envelope c):
 *    K = <|c - <c>|^4> / <|c - <c>|^2>^2 - 2          (0 for complex Gaussian noise)
 * with <.> the mean over the node's samples after its first 16 (the start-up transient of the
 * 17-tap filters, as in Antoni's code), and K = 0 for a band whose power is below 1e-30 of the
 * record's (round-off only). Two departures from Antoni's MATLAB code, both so that every cell is
 * the same estimator of the same quantity: (1) level 0 is the kurtosis of z itself, where his code
 * takes the real-signal kurtosis <x^4>/<x^2>^2 - 3, which for a narrow-band signal is 1.5 times the
 * complex-envelope value and favours level 0; (2) the tree is fed z instead of the real x, whose
 * negative-frequency image would pass the skirts of h0 and h1 (they reach -0.075 and 0.575 cycles
 * per sample) and make the bands at DC and Nyquist of white noise read K of about +0.17 instead
 * of 0 (measured: 15 standard deviations on 2^17 samples).
 * The map: rows are the levels 0, 1, 1 + log2(3) - 1, 2, 2 + log2(3) - 1, ..., levels - 1 +
 * log2(3) - 1, levels (2 levels rows in all); a row at level k holds nb = 2^k bands (k integer) or
 * nb = 3 2^(k - log2 3) bands (the ternary rows), band b spanning [b, b + 1) fs_hz / (2 nb) Hz.
 * The chosen band is the cell of largest K (first in row order, then band order, on a tie),
 * among the bands at least min_bw_hz wide and inside [f_lo_hz, f_hi_hz].
 * Cost: the filters are evaluated only at the kept samples, and the children of a split share
 * their prototype (h1[i] = h0[i] j^i, t_k[i] = t_0[i] exp(j pi k i / 3)), so one pass makes all of
 * them: each tree level costs about 8.5 (two-band) + 8.3 (three-band) complex multiply-adds per
 * input sample, plus one real FFT pair of n for the analytic signal; memory about 64 bytes per
 * sample.
 *
 * ---- The envelope-spectrum criterion ----
 * The kurtosis of a band's complex envelope is large when the band holds isolated transients. When
 * the structure rings longer than the time between impacts (the built-in pulse's modes decay in
 * 22-68 ms, the paper's impacts come every 12.3 ms), the resonance band's envelope is a sawtooth
 * that hardly leaves its mean: K is negative there (close to a tone's -1), the band where the
 * fault is plainest reads as the least impulsive, and the largest K falls on a band of noise
 * (docs/diagnose.md, "What the kurtogram finds on the hybrid model"). The envelope's periodicity
 * still shows in its spectrum: a few lines holding most of the energy. REB_KURTOGRAM_ENVELOPE_SPECTRUM
 * measures that, the criterion of Barszcz & Jablonski's protrugram ("A novel method for the
 * optimal band selection for vibration signal demodulation and comparison with the Kurtogram",
 * MSSP 25 (2011) 431-451) and of Wang et al.'s enhanced kurtogram (MSSP 35 (2013) 176-199), here
 * on the same tree and with the same selection rule. With e = |c|^2 - <|c|^2> over the band's
 * samples after the first 16, p_k = |DFT(e)_k|^2 for k = 1..K (the envelope frequencies up to
 * es_max_hz, whole blocks of B = 32 bins), each divided by the mean of its block, q_k = p_k / <p>:
 *    K_es = (B + 1) / B <q^2> - 2
 * The block means take out the envelope spectrum's slow shape (for band-limited noise it falls
 * linearly to 0 at the band width, which alone would read 2/3); for noise the p_k are exponential,
 * E<q^2> = 2 B / (B + 1) exactly (a flat Dirichlet), so K_es is 0 on average; lines make it large.
 * It costs one real FFT of each band's length (about one FFT of n per row).
 *
 * ---- STFT spectral kurtosis (J. Antoni, "The spectral kurtosis: a useful tool for
 * characterising non-stationary signals", MSSP 20 (2006) 282-307, Eq. 17) ----
 *    SK(f_k) = <|X_i(f_k)|^4> / <|X_i(f_k)|^2>^2 - 2
 * with X_i the DFT of frame i of `window` samples (Hann, DFT-even), frames `hop` samples apart
 * (only whole frames; the record's mean removed first), f_k = k fs_hz / window, k = 0..window/2.
 * For stationary Gaussian noise SK = 0 except at DC and Nyquist, where X is real and SK = 1.
 *
 * Objects follow the create/execute/destroy pattern: buffers and FFT plans are made in create
 * (FFTW_ESTIMATE under the library's planner lock); execute never allocates and may run in
 * several threads on different objects at once. The library never prints.
 *
 * Copyright (C) 2026 the rebsim authors. SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_KURTOGRAM_H
#define REBSIM_KURTOGRAM_H

#include <stddef.h>

#include "rebsim/error.h"
#include "rebsim/results.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What is measured in each band of the tree. */
typedef enum {
    REB_KURTOGRAM_KURTOSIS = 0,         /* Antoni's: the kurtosis of the complex envelope (above) */
    REB_KURTOGRAM_ENVELOPE_SPECTRUM     /* the kurtosis of the squared envelope's spectrum (below) */
} reb_kurtogram_criterion;

/* The deepest tree the object accepts (bands of fs_hz / 2^17). */
#define REB_KURTOGRAM_MAX_LEVELS 16u

typedef struct {
    size_t n;          /* record length in samples; n >= 2^(levels + 7) (Antoni: at most
                          log2(n) - 7 levels), n <= INT_MAX */
    double fs_hz;      /* sample rate in Hz, finite and > 0 */
    unsigned levels;   /* deepest dyadic level, 1..REB_KURTOGRAM_MAX_LEVELS; default 7 */
    double min_bw_hz;  /* selection: only bands at least this wide (Hz, >= 0); default 0 = any */
    double f_lo_hz;    /* selection: only bands whose lower edge is >= f_lo_hz; default 0 */
    double f_hi_hz;    /* selection: only bands whose upper edge is <= f_hi_hz; 0 (default) = the
                          Nyquist frequency */
    reb_kurtogram_criterion criterion; /* default REB_KURTOGRAM_KURTOSIS */
    double es_max_hz;  /* envelope-spectrum criterion: only envelope frequencies up to this (Hz, the
                          range a diagnosis reads; >= 0); default 0 = the whole envelope spectrum */
} reb_kurtogram_config;

/* n samples at fs_hz, 7 levels, no selection limits. */
reb_kurtogram_config reb_kurtogram_config_default(size_t n, double fs_hz);

/* The most levels a record of n samples allows: floor(log2(n)) - 7, at most
 * REB_KURTOGRAM_MAX_LEVELS; 0 when n < 256. */
unsigned reb_kurtogram_max_levels(size_t n);

/* One band of the map. */
typedef struct {
    size_t row;      /* map row, 0 .. 2 levels - 1 */
    size_t band;     /* band index in its row, 0 .. nb - 1 */
    double level;    /* the row's level: k, or k + log2(3) - 1 for a ternary row */
    double lo_hz, hi_hz, fc_hz, bw_hz; /* edges, centre and width in Hz */
    double kurtosis; /* K of that band (dimensionless) */
} reb_kurtogram_band;

typedef struct reb_kurtogram reb_kurtogram;

/* Plan a fast kurtogram. Returns REB_OK, REB_EINVAL (fs_hz not finite and > 0, levels outside
 * 1..REB_KURTOGRAM_MAX_LEVELS, n too short for the levels (the message gives the limit), n above
 * INT_MAX, a negative or non-finite selection limit, f_hi_hz <= f_lo_hz), REB_ENOMEM, REB_EINTERNAL
 * (FFTW could not plan). *out is NULL on failure. */
int reb_kurtogram_create(reb_kurtogram **out, const reb_kurtogram_config *cfg);

/* Compute the map of x[n] (not modified, caller-owned) and choose the band: *best (may be NULL).
 * Returns REB_OK; REB_EINVAL (a NaN or infinite sample: its index in the message); REB_ENODATA
 * (no band satisfies the selection limits: the map is still computed). Does not allocate. */
int reb_kurtogram_execute(reb_kurtogram *k, const double *x, reb_kurtogram_band *best);

/* Map access (valid after an execute, until the next one or destroy). */
size_t reb_kurtogram_rows(const reb_kurtogram *k);                /* 2 levels */
double reb_kurtogram_row_level(const reb_kurtogram *k, size_t row); /* 0, 1, 1.585, 2, ... */
size_t reb_kurtogram_row_bands(const reb_kurtogram *k, size_t row); /* nb of the row */
/* K of the row's bands, nb values (borrowed, owned by k). row < rows (assert). */
const double *reb_kurtogram_row(const reb_kurtogram *k, size_t row);
/* Describe band `band` of row `row` into *b. REB_OK or REB_ERANGE (row or band out of range). */
int reb_kurtogram_band_get(const reb_kurtogram *k, size_t row, size_t band, reb_kurtogram_band *b);
/* The map on a regular grid for images: grid[row * cols + c] (caller array of rows x cols,
 * cols = reb_kurtogram_grid_cols(k) = 3 2^levels) = K of the band of that row that contains the
 * frequency (c + 1/2) fs_hz / (2 cols). */
size_t reb_kurtogram_grid_cols(const reb_kurtogram *k);
void reb_kurtogram_grid(const reb_kurtogram *k, double *grid);
/* The map as a results table (results.h) "kurtogram": one row per band, in row order then band
 * order, columns level (1), row (1), band (1), lo_hz, hi_hz, fc_hz (Hz) and kurtosis (1); no axis.
 * t and cols[7] are the caller's; the columns point into k (valid until the next execute). */
#define REB_KURTOGRAM_TABLE_COLUMNS 7
void reb_kurtogram_table(const reb_kurtogram *k, reb_results_table *t, reb_results_column *cols);

/* The configuration the object was made with. */
const reb_kurtogram_config *reb_kurtogram_config_get(const reb_kurtogram *k);

void reb_kurtogram_destroy(reb_kurtogram *k); /* accepts NULL */

/* ---- STFT spectral kurtosis ---- */
typedef struct {
    size_t n;       /* record length in samples, >= window */
    double fs_hz;   /* sample rate in Hz, finite and > 0 */
    size_t window;  /* frame length in samples, 4 .. min(n, INT_MAX) */
    size_t hop;     /* frame step in samples, 1 .. window; default window / 4 (75 % overlap) */
} reb_sk_config;

/* n samples at fs_hz, frames of `window` samples, hop window / 4 (at least 1). */
reb_sk_config reb_sk_config_default(size_t n, double fs_hz, size_t window);

typedef struct reb_sk reb_sk;

/* Returns REB_OK, REB_EINVAL (a field out of range), REB_ENOMEM, REB_EINTERNAL (FFTW). */
int reb_sk_create(reb_sk **out, const reb_sk_config *cfg);
/* sk[window / 2 + 1] = SK(f_k) of x[n] (see above); *n_frames (may be NULL) = frames averaged
 * (1 + (n - window) / hop). Returns REB_OK or REB_EINVAL (a NaN/infinite sample). A bin whose
 * power is below 1e-30 of the largest bin's gets SK = 0. Does not allocate. */
int reb_sk_execute(reb_sk *s, const double *x, double *sk, size_t *n_frames);
void reb_sk_destroy(reb_sk *s); /* accepts NULL */

#ifdef __cplusplus
}
#endif
#endif
