/* rebsim: instantaneous shaft speed from the vibration signal itself (no tacho).
 *
 * The speed is read from a component whose frequency is a known multiple of the shaft speed:
 * order K cycles per shaft revolution (1 for the 1x shaft line of a real machine; the fault order,
 * e.g. BPFO 4.88, for the impact rate of a bearing fault). Two steps, after Urbanek, Barszcz and
 * Antoni, "A two-step procedure for estimation of instantaneous rotational speed with large
 * fluctuations", MSSP 38 (2013) 96-102: a coarse estimate from the time-frequency ridge, refined by
 * phase demodulation of the component around it (Bonnardot, El Badaoui, Randall, Daniere,
 * Guillet, "Use of the acceleration signal of a gearbox in order to perform angular resampling
 * (with limited speed fluctuation)", MSSP 19 (2005) 766-785). The ridge score combines several
 * harmonics of the component, in the spirit of the multi-order approach of Leclere, Andre, Antoni,
 * "A multi-order probabilistic approach for Instantaneous Angular Speed tracking", MSSP 81 (2016)
 * 375-386 (rebsim uses a deterministic harmonic score and dynamic programming, not their
 * probabilistic model). Details and measured accuracy: docs/runup.md.
 *
 * 1. Signal analysed. REB_TACHOLESS_ENVELOPE: the envelope of envelope.h (band hp_hz..bp_hi_hz,
 *    |analytic signal|, low-pass lp_hz, mean removed): a bearing fault's impacts repeat at
 *    K f_shaft and the hybrid model has no shaft line in the raw spectrum, only in the envelope.
 *    REB_TACHOLESS_DIRECT: the record as given (a raw vibration with a shaft line, or an envelope
 *    computed elsewhere), low-passed at f_max_hz (zero-phase Butterworth, order 8 per pass).
 *    Either is decimated by D = max(1, floor(fs_hz / (4 f_max_hz))) to fa = fs_hz / D.
 * 2. Ridge (coarse speed). STFT (stft.h, Hann, window window_s, hop hop_s, zero-padded to the
 *    next power of two >= 4 window lengths) of the decimated signal, one frame at a time. For each
 *    candidate shaft speed c (n_speeds values evenly spaced over rpm_lo..rpm_hi) and frame j:
 *      score_j(c) = sum_{h in H(c)} [L_j(h K c) - L_j((h - 1/2) K c)] / sqrt(|H(c)|),
 *    L_j = natural log of the frame's amplitude (linear interpolation between bins, floor 1e-9 of
 *    the frame's largest bin), H(c) = {1 .. harmonics} with h K c <= f_max_hz: the contrast of each
 *    harmonic over the valley half a harmonic below it, summed as a z-score so that a candidate at
 *    a multiple or a fraction of the true speed (which explains only part of the harmonics, or
 *    puts half of its "harmonics" in valleys) scores less than the true one. The ridge maximises
 *      sum_j score_j(c_j) - sum_j ((c_j - c_{j-1}) 60 / (accel_rpm_s hop_s))^2
 *    over all paths (dynamic programming, exact; steps are limited to 3 accel_rpm_s hop_s, whose
 *    cost 9 no single frame's evidence outweighs in practice), optionally starting within
 *    max(2 grid steps, 2 %) of start_rpm; each frame's speed is refined between grid points by a
 *    parabola through the scores.
 * 3. Refinement (bandwidth_hz > 0), the phase demodulation. The ridge, interpolated to the
 *    decimated grid and extended along the least-squares line of its first and last 8 frames, is
 *    smoothed to bandwidth_hz; then `iterations` times: theta = integral of the speed; for each of
 *    the refine_harmonics first harmonics h, z = s exp(-2 pi j h K theta) (the component moved to
 *    0 Hz) is smoothed with the capture bandwidth b_c = max(bandwidth_hz, 0.3 K rpm_lo / 60) (the
 *    time-varying band-pass of width 2 b_c around h K times the current estimate, which keeps the
 *    neighbouring harmonics, K rpm_lo / 60 away, out), the speed is corrected by
 *    d arg z / dt / (2 pi h K) (harmonics weighted by |z|^2 h^2), and the result is smoothed to
 *    bandwidth_hz with that weight (where the component fades its phase says little and the speed
 *    is carried over from around it), then held inside the search range. The smoother is the
 *    Whittaker-Henderson smoother of order 2, the smoothness term of the Vold-Kalman filter
 *    (Vold, Leuridan, SAE 931288, 1993; Tuma, "Vehicle gearbox noise and vibration", Wiley 2014):
 *    y minimises sum w_i (y_i - x_i)^2 + lambda sum (y_{i+1} - 2 y_i + y_{i-1})^2, with interior
 *    response 1 / (1 + lambda (2 sin(pi f / fa))^4) and lambda = (2 sin(pi b / fa))^-4 halving a
 *    sine of b Hz; it needs no end extension (near an end it continues a straight line, like a
 *    natural spline), one banded Cholesky solve (GSL) per pass. Speed fluctuations faster than
 *    about bandwidth_hz are not followed; the error from a random impact-to-impact jitter sigma at
 *    an impact rate R falls roughly as sigma sqrt(2 bandwidth_hz / R), and is largest within half
 *    a window of the record's ends, where the estimate rests on one side only (report span).
 * 4. Output: the speed in Hz on the signal's sample grid (linear interpolation of the decimated
 *    estimate). Shaft markers follow from it with reb_markers_reconstruct (marker.h, order 1).
 *
 * Memory (allocated in create): ENVELOPE: the envelope object (envelope.h) and one record-length
 * buffer; DIRECT: one record-length buffer and its filter; both: the decimated signal and about
 * 19 values per decimated sample (n / D: buffers and the smoothers' band matrices), the STFT of
 * one frame, and the ridge's back-pointers, 2 bytes per frame and candidate. execute does not allocate. Deterministic: one thread, the same
 * input gives the same output bit for bit.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_TACHOLESS_H
#define REBSIM_TACHOLESS_H

#include <stddef.h>

#include "rebsim/error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    REB_TACHOLESS_ENVELOPE = 0, /* track the component in the envelope (bearing-fault impacts) */
    REB_TACHOLESS_DIRECT        /* track it in the record as given (a shaft line in a raw signal) */
} reb_tacholess_source;

typedef struct {
    double fs_hz;           /* sample rate in Hz (finite > 0) */
    size_t n;               /* record length in samples */
    double order;           /* K: cycles of the tracked component per shaft revolution (finite > 0) */
    double rpm_lo, rpm_hi;  /* search range of the shaft speed in rpm, 0 < rpm_lo < rpm_hi */
    double start_rpm;       /* speed at the start of the record, in rpm inside the range, or NAN (free) */
    reb_tacholess_source source; /* default REB_TACHOLESS_ENVELOPE */
    double hp_hz;           /* ENVELOPE: high-pass before the envelope, Hz (0 = none); default 2000 */
    double bp_hi_hz;        /* ENVELOPE: upper band edge, Hz (0 = none); default 0 */
    double lp_hz;           /* ENVELOPE: envelope low-pass, Hz (> 0); default 500 */
    int filter_order;       /* ENVELOPE: Butterworth order per pass of the band filters; default 4 */
    double f_max_hz;        /* top of the analysed band, Hz, < fs_hz / 2; 0 = automatic: lp_hz for
                               ENVELOPE, min(0.45 fs_hz, 1.2 harmonics K rpm_hi / 60) for DIRECT */
    unsigned harmonics;     /* harmonics of the component scored by the ridge search, 1..64; default 10 */
    double window_s;        /* STFT window in s; 0 = automatic: 4 periods of the slowest fundamental,
                               4 / (K rpm_lo / 60), for ENVELOPE, 8 periods for DIRECT (a raw
                               signal holds more lines near the shaft's), at most the record */
    double hop_s;           /* STFT hop in s; 0 = window_s / 8 */
    size_t n_speeds;        /* candidate speeds over the range, 16..65535; default 256 */
    double accel_rpm_s;     /* ridge smoothness: a speed change at this rate costs one unit of score
                               per frame (finite > 0); default 2000 rpm/s */
    double bandwidth_hz;    /* refinement bandwidth in Hz, 0 = off (the ridge only), else
                               0 < bandwidth_hz < K rpm_lo / 120 (half the harmonic spacing) and
                               >= fa / 3000 (the smoother's conditioning); default
                               min(3, K rpm_lo / 240) */
    unsigned iterations;    /* refinement passes, 1..20; default 4 */
    unsigned refine_harmonics; /* harmonics of the component used by the refinement, 1..harmonics;
                               default 1 (harmonics above f_max_hz at rpm_hi are skipped) */
    reb_cancel_fn cancel;   /* cancellation (error.h): polled by execute after the envelope (or
                               filter), every 64 STFT frames and before each refinement pass;
                               nonzero stops it with REB_ECANCELED. NULL (default) = never */
    void *cancel_user;      /* passed to cancel */
} reb_tacholess_config;

/* The defaults above for a record of n samples at fs_hz, tracking order K within rpm_lo..rpm_hi
 * (fields that depend on them are computed in create when left at 0). */
reb_tacholess_config reb_tacholess_config_default(double fs_hz, size_t n, double order, double rpm_lo,
                                                  double rpm_hi);

typedef struct {
    size_t n_frames;          /* STFT frames of the ridge search */
    double window_s, hop_s;   /* the STFT used */
    double fs_analysis_hz;    /* fa, the rate after decimation */
    double f_max_hz;          /* top of the analysed band */
    double bandwidth_hz;      /* refinement bandwidth (0: none) */
    double mean_rpm, min_rpm, max_rpm; /* of the estimated speed over the record */
    double ridge_score;       /* mean over frames of the ridge's score (z-score units, see above):
                                 about 1 or less means the component is not seen */
    size_t frames_at_limit;   /* ridge frames on the lowest or highest candidate: when many, the
                                 speed may lie outside rpm_lo..rpm_hi */
    double span_lo_s, span_hi_s; /* the first and last frame centres: between them every estimate
                                 rests on data on both sides; outside them (half a window at each
                                 end) the speed is extrapolated from one side and less accurate */
} reb_tacholess_report;

typedef struct reb_tacholess reb_tacholess;

/* Plan the estimation for records of cfg->n samples.
 * Returns REB_OK, REB_EINVAL (a field out of range, named in the message: order, speeds, a band
 * at or above Nyquist, the fundamental K rpm_hi / 60 above f_max_hz, bandwidth_hz at or above half
 * the harmonic spacing, a record shorter than 16 samples after decimation or than one window),
 * REB_ENOMEM, REB_EINTERNAL (FFTW could not plan). *out is NULL on failure. */
int reb_tacholess_create(reb_tacholess **out, const reb_tacholess_config *cfg);

/* speed_hz[n] = estimated shaft speed in Hz at t = i / fs_hz (caller-owned); rep (may be NULL)
 * receives the summary above. x[n] is not modified.
 * Returns REB_OK, REB_EINVAL (a NaN or infinite sample) or REB_ECANCELED (cfg.cancel asked to
 * stop; speed_hz and rep are then not set, the object stays usable). Does not allocate. */
int reb_tacholess_execute(reb_tacholess *t, const double *x, double *speed_hz, reb_tacholess_report *rep);

/* The ridge of the last execute: n_frames coarse speeds in Hz (before refinement) at the frame
 * times t0_s + j dt_s. Borrowed, valid until the next execute or destroy; NULL before the first. */
const double *reb_tacholess_ridge(const reb_tacholess *t, size_t *n_frames, double *t0_s, double *dt_s);

/* The configuration with the automatic fields filled in (window, hop, f_max, bandwidth). */
const reb_tacholess_config *reb_tacholess_config_of(const reb_tacholess *t);

void reb_tacholess_destroy(reb_tacholess *t); /* accepts NULL */

/* ---- error of an estimated speed against a known one ---- */
typedef struct {
    double rms_pct;     /* RMS of (estimate - truth) over the samples, in % of the mean true speed */
    double max_pct;     /* largest |estimate - truth|, in % of the mean true speed */
    double mean_pct;    /* mean of (estimate - truth), in % of the mean true speed (a bias or slip) */
    double mean_true_hz;/* mean of the true speed in Hz */
    size_t n;           /* samples compared */
} reb_tacholess_error;

/* Compare est_hz[n] with true_hz[n] (same grid). Returns REB_OK, REB_EINVAL (n = 0, a NaN or
 * negative value, a mean true speed of 0). Allocates nothing. */
int reb_tacholess_compare(const double *est_hz, const double *true_hz, size_t n, reb_tacholess_error *out);

#ifdef __cplusplus
}
#endif
#endif
