/* rebsim: angular resampling (computed order tracking, Sec. 3.2.4 of Jablonski 2022), the
 * envelope order spectrum (Sec. 3.2.5) and a sharpness (smearing) measure of spectral lines.
 *
 * Resampling: each marker interval [t_k, t_{k+1}] is one cycle (a shaft revolution for shaft
 * markers, one bearing period for bearing-rate or pre-generated markers) and is sampled at
 * samples_per_cycle equal angle steps. The time of angle-domain sample j = k spc + i is
 *   map LINEAR (the paper's):  t = t_k + (i / spc) (t_{k+1} - t_k)  (constant speed within a cycle)
 *   map CUBIC:                 a cubic Hermite curve t(c) through (k, t_k), slopes
 *                              (t_{k+1} - t_{k-1}) / 2 inside, second-order one-sided at the ends
 * and the signal is interpolated there: linear, natural cubic spline or Steffen's monotone cubic
 * (the values of GSL's gsl_interp_linear, gsl_interp_cspline and gsl_interp_steffen, computed on
 * the uniform sample grid without GSL's per-sample tables). Output length (m - 1) spc samples for m
 * markers; the angle axis in cycles is j / spc, in shaft revolutions j / (spc order) (divide by
 * the order), so the angle-domain rate is spc * order samples per shaft revolution.
 * Optional anti-alias: a zero-phase Butterworth low-pass (envelope.h) at antialias_hz before
 * interpolation; choose it below (spc / 2) times the lowest marker rate in cycles per second.
 *
 * Envelope order spectrum: the envelope chain of envelope.h run on the angle-domain signal with
 * "sample rate" spc * order samples per revolution and the cut-offs converted from Hz to shaft
 * orders by dividing by the nominal shaft speed shaft_hz (the paper divides additionally by the
 * characteristic order when the axis is in bearing cycles; with the axis in shaft revolutions, as
 * here, that division is already contained in the rate spc * order). The spectrum is in shaft
 * orders, bin spacing 1 / R order, R = (m - 1) / order revolutions; amplitude scaling as spectrum.h.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_ORDER_H
#define REBSIM_ORDER_H

#include <stddef.h>
#include "rebsim/envelope.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { REB_ORDER_LINEAR = 0, REB_ORDER_CSPLINE, REB_ORDER_STEFFEN } reb_order_interp;
typedef enum { REB_MAP_LINEAR = 0, REB_MAP_CUBIC } reb_angle_map;

typedef struct {
    double fs_hz;              /* sample rate of the time signal in Hz (> 0) */
    double order;              /* marker cycles per shaft revolution (> 0): 1 shaft, e.g. 4.88 bearing */
    size_t samples_per_cycle;  /* angle samples per marker interval (>= 2); default 64 */
    reb_order_interp interp;   /* signal interpolation; default REB_ORDER_CSPLINE */
    reb_angle_map map;         /* time-angle map between markers; default REB_MAP_LINEAR (paper) */
    double antialias_hz;       /* low-pass before resampling in Hz, 0 = off (default), < fs_hz / 2 */
    int antialias_order;       /* Butterworth order per pass, default 8 */
} reb_resample_config;

reb_resample_config reb_resample_config_default(double fs_hz, double order);

/* Automatic samples per cycle for the markers t_s[m] of a signal at fs_hz: the smallest integer of
 * the form 2^a 3^b 5^c 7^d that is >= max(8, ceil(fs_hz x the longest marker interval)). The angle
 * grid is then never coarser than the time grid, and the angle-domain length (m - 1) spc gets no
 * large prime factor from spc (FFTW is up to 3 times slower on a length with a large prime factor;
 * those of m - 1 remain). Returns 0 for m < 2, fs_hz not > 0, or markers not increasing. */
size_t reb_order_auto_spc(const double *t_s, size_t m, double fs_hz);

typedef struct reb_resampler reb_resampler;

/* Plan the resampling of signals of n samples at the markers t_s[m] (copied; s, strictly
 * increasing, within [0, (n - 1) / fs_hz]).
 * Returns REB_OK, REB_EINVAL (m < 2, markers not increasing, a field out of range, n below the
 * interpolation's minimum: 2 linear, 3 cubic), REB_ERANGE (a marker outside the signal), REB_ENOMEM. */
int reb_resampler_create(reb_resampler **out, const reb_resample_config *cfg, size_t n,
                         const double *t_s, size_t m);
/* Angle-domain length (m - 1) * samples_per_cycle. */
size_t reb_resampler_len(const reb_resampler *r);
/* y[len] = x[n] at the equal-angle instants; t_out[len] (may be NULL) their times in s;
 * angle_rev[len] (may be NULL) the angle axis in shaft revolutions from the first marker.
 * Returns REB_OK or REB_EINVAL (NaN sample). Does not allocate. */
int reb_resampler_execute(reb_resampler *r, const double *x, double *y, double *t_out,
                          double *angle_rev);
void reb_resampler_destroy(reb_resampler *r);

/* ---- envelope order spectrum ---- */
typedef struct {
    reb_resample_config resample;
    double shaft_hz;      /* nominal shaft speed in Hz (> 0) converting the Hz cut-offs into orders */
    reb_envelope_config env; /* cut-offs in Hz (hp_hz, bp_hi_hz, lp_hz), orders, kind, window;
                                its n and fs_hz are set internally */
} reb_order_config;

/* Resampling defaults, shaft_hz, and the envelope defaults of envelope.h (2000 Hz / 500 Hz). */
reb_order_config reb_order_config_default(double fs_hz, double order, double shaft_hz);

typedef struct reb_order_analysis reb_order_analysis;

/* Same codes as reb_resampler_create and reb_envelope_create (a converted cut-off at or above the
 * angle-domain Nyquist order, spc * order / 2, is REB_EINVAL). */
int reb_order_create(reb_order_analysis **out, const reb_order_config *cfg, size_t n,
                     const double *t_s, size_t m);
/* Convenience for Sec. 3.2.3-3.2.5 in one call: markers reconstructed from the speed array
 * speed_hz[n_speed] (shaft speed in Hz on the signal's sample grid; reb_markers_reconstruct with
 * order cfg->resample.order, phase 0, exact refinement), then reb_order_create for signals of
 * n_signal samples. Returns the codes of both, and REB_EINVAL when n_speed != n_signal (signal and
 * speed of different lengths). */
int reb_order_create_from_speed(reb_order_analysis **out, const reb_order_config *cfg,
                                size_t n_signal, const double *speed_hz, size_t n_speed);
size_t reb_order_len(const reb_order_analysis *o);          /* angle samples N */
size_t reb_order_spectrum_len(const reb_order_analysis *o); /* N / 2 + 1 */
double reb_order_df(const reb_order_analysis *o);           /* order bin spacing 1 / R */
double reb_order_samples_per_rev(const reb_order_analysis *o);
/* angle[N] (may be NULL): angle-domain signal; env[N] (may be NULL): its envelope;
 * amp[N/2+1]: envelope order spectrum, bin k at k * reb_order_df() shaft orders.
 * Returns REB_OK or REB_EINVAL (NaN sample). */
int reb_order_execute(reb_order_analysis *o, const double *x, double *angle, double *env, double *amp);
const reb_resampler *reb_order_resampler(const reb_order_analysis *o);
void reb_order_destroy(reb_order_analysis *o);

/* ---- sharpness (smearing) of a spectral line ----
 * In a one-sided amplitude spectrum amp[n_bins] with bin spacing df (Hz or order), the line near
 * `center` is the largest bin within center +/- half_band, at position f_peak. Then
 *   sharpness    = sum of amp^2 over bins within f_peak +/- half_peak
 *                  / sum of amp^2 over bins within center +/- half_band          (0..1)
 *   peak_to_mean = amp[peak] / mean of amp over center +/- half_band
 * A line whose energy stays in its bin gives sharpness near 1; a smeared line (speed fluctuation
 * or jitter not compensated) spreads its energy and gives a small value. rebsim's reports use
 * half_band = 0.25 order and half_peak = one bin (of the spectrum measured; the Hz spectrum of a
 * 1 s record at ~16.7 Hz shaft speed has bins of 0.06 order, like an order spectrum of 16.7 rev).
 *
 * What it measures as records get long: the share of the line's energy within one bin, and a bin
 * is 1 / record length (1 / revolutions in orders). A fault line whose phase wanders relative to
 * the markers - the 2 % impact jitter accumulates as a random walk against the shaft angle, so
 * every reconstructed marker set sees it, however exact its speed - has a Lorentzian shape of
 * half width Gamma_h = pi h^2 order sigma^2 orders (harmonic h, jitter sigma; 0.0061 order at 1x
 * for the paper's 4.88 and 2 %), independent of the record length. Its sharpness is then of the
 * order of arctan(1.5 bin / Gamma_h) / arctan(half_band / Gamma_h) (an estimate: 0.15 at 60 s,
 * 0.016 at 10 min): near 1 while a bin is wider than Gamma_h (1 s: 0.06 order), and falling as
 * bins narrow, faster at higher harmonics, with the markers unchanged. Measured on the reference
 * case at 60 s (0.001-order bins): shaft / bearing-rate markers 0.27 / 0.25 at 1x, 0.02-0.06 at
 * 2x-5x, with a bearing-rate speed error of 0.004 Hz; 0.03 at 10 min. It compares the line with the record's resolution; a low value on a long
 * record says the line is narrower than the band but wider than a bin, not that the markers
 * failed (their speed error says that). Pre-generated markers follow the impacts themselves and
 * keep their lines within a bin at any length.
 *
 * Noise floor: floor = the lower median (the ceil(m / 2)-th smallest) of amp over the m flank bins
 * beside the band, half_band < |f - center| <= REB_SHARPNESS_FLOOR_SPAN x half_band (DC left out;
 * the line's energy, smeared or not, stays in the band; the whole neighbourhood if the spectrum's
 * end leaves no flank). floor_threshold is the t at which noise alone - every amplitude Rayleigh
 * of one scale - puts the largest of the band's M bins above t x floor with probability
 * REB_SHARPNESS_FALSE_ALARM (0.01), the floor's own spread included: the floor's quantile u is
 * Beta(k, m - k + 1) and P_fa(t) = int beta(u) [1 - (1 - (1 - u)^(t^2))^M] du (Gauss-Legendre,
 * bisection; e.g. 3.63 for M = 11, m = 30; 3.97 for M = 501, m = 1500; 4.35 for M = 5001, m =
 * 15000; checked against scipy and by simulation in test_order). above_floor = 1 when amplitude
 * >= floor_threshold x floor: the peak is a line; 0: it is not above the noise floor, and f_peak
 * is the position of a noise maximum, not of a line (its sharpness then measures noise too). */
#define REB_SHARPNESS_FALSE_ALARM 0.01
#define REB_SHARPNESS_FLOOR_SPAN 4.0

typedef struct {
    size_t bin;          /* bin of the peak */
    double f_peak;       /* bin * df */
    double amplitude;    /* amp[bin] */
    double sharpness;
    double peak_to_mean;
    double floor;        /* lower median of amp over the flanks (above) */
    double floor_threshold; /* t above */
    size_t band_bins;    /* M */
    size_t floor_bins;   /* bins of the floor's median */
    int above_floor;     /* amplitude >= floor_threshold * floor */
} reb_sharpness;

/* Allocates a copy of the flanks' amplitudes for the median and a quadrature table (~0.1 ms).
 * Returns REB_OK, REB_EINVAL (df, half_band, half_peak not > 0, center NaN), REB_ENODATA (no bin in
 * the band or no energy in it), REB_ENOMEM. */
int reb_sharpness_measure(const double *amp, size_t n_bins, double df, double center,
                          double half_band, double half_peak, reb_sharpness *out);

#ifdef __cplusplus
}
#endif
#endif
