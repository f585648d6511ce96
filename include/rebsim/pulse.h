/* rebsim: the base pulse (Sec. 2.2 of Jablonski 2022): a built-in synthetic stand-in, the decay
 * time, and the workshop that finds, rates and cuts hammer hits in a recording (docs/pulse.md).
 *
 * Units: samples are in the unit of the recording (the built-in pulse is in g); times in s,
 * frequencies in Hz. Every function returns REB_OK or a negative REB_E* code with a one-line
 * reb_last_error() message. Arrays passed in are owned by the caller; arrays returned through
 * `double **` / `reb_hit **` are newly malloc'ed and freed by the caller with free().
 *
 * Copyright (C) 2026 the rebsim authors. SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_PULSE_H
#define REBSIM_PULSE_H

#include <stddef.h>

#include "rebsim/error.h" /* REB_OK, REB_E*, reb_last_error() */

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------------------------------
 * Built-in synthetic base pulse
 *
 * NOT A MEASUREMENT. A stand-in for the paper's measured hammer pulse, computed by code: the
 * response of six damped modes (1.85 kHz dominant, 6.3 kHz second, weaker 0.7, 3.4, 4.7, 9.8 kHz;
 * decay constants 8-68 ms) to a 0.1 ms half-sine hammer contact, in continuous time (evaluated in
 * closed form at t = i / fs_hz, so every rate samples the same curve; modes at or above 0.45 fs_hz
 * are left out instead of aliasing). Scaled to a 50 g peak, plus Gaussian noise of 1 mg RMS
 * (gsl_rng_mt19937, fixed seed: the pulse is identical run after run), then quantised as a 24-bit
 * ADC with a +/-55 g range would (2^24 codes, step 110/2^24 g, round to nearest, clipped to the
 * range). At 25 kHz: 12500 samples, peak 50 g, ~12000 distinct values, decay time ~0.45 s.
 * ---------------------------------------------------------------------------------------------- */

#define REB_PULSE_BUILTIN_LENGTH_S 0.5     /* fixed length in s */
#define REB_PULSE_BUILTIN_FULL_SCALE_G 55.0 /* ADC range +/- this, in g */
/* Rates the built-in pulse exists at: below 1600 Hz even its lowest mode (700 Hz) would lie above
 * 0.45 fs and be left out, leaving nothing. */
#define REB_PULSE_BUILTIN_MIN_FS_HZ 1600.0
#define REB_PULSE_BUILTIN_MAX_FS_HZ 1e6

/* Number of samples of the built-in pulse at fs_hz: round(0.5 * fs_hz); 0 when fs_hz is invalid
 * (not finite, or outside REB_PULSE_BUILTIN_MIN_FS_HZ .. REB_PULSE_BUILTIN_MAX_FS_HZ). */
size_t reb_pulse_builtin_length(double fs_hz);

/* Fill out[n] with the built-in pulse at fs_hz. fs_hz finite, 1600 <= fs_hz <= 1e6; n must equal
 * reb_pulse_builtin_length(fs_hz). Returns REB_OK, REB_EINVAL (fs_hz or n), REB_ENOMEM. */
int reb_pulse_builtin_fill(double fs_hz, double *out, size_t n);

/* As fill, into a new array: *pulse (caller frees with free()), *n samples. On failure *pulse is
 * NULL and *n 0. Returns as fill. */
int reb_pulse_builtin(double fs_hz, double **pulse, size_t *n);

/* "synthetic built-in stand-in pulse (not a measurement): ..." for every output's metadata. Static. */
const char *reb_pulse_builtin_label(void);

/* ------------------------------------------------------------------------------------------------
 * Decay time (docs/pulse.md)
 *
 * Envelope e(j) = RMS of x over the window [j, j + W) of W = round(window_s * fs_hz) samples,
 * for every start j = 0 .. n - W. Threshold thr = max(max_j e(j) * 10^(-drop_db/20),
 * noise_factor * noise_rms). The decay time is the centre time, (j + W/2) / fs_hz, of the first
 * window after the last window with e >= thr: from then on the envelope stays below thr for the
 * rest of the record. Measured from x[0]. If the last window is still above thr, the pulse has not
 * decayed within the record: decay time = n / fs_hz and *decayed = 0.
 * ---------------------------------------------------------------------------------------------- */

typedef struct {
    double window_s;     /* RMS window in s, > 0; default 0.010 */
    double drop_db;      /* fall below the envelope maximum, dB, > 0; default 60 */
    double noise_factor; /* threshold floor = noise_factor * noise_rms, >= 0; default 2 */
} reb_decay_config;

reb_decay_config reb_decay_config_default(void);

/* Decay time of x[n] sampled at fs_hz. noise_rms: RMS of the pre-hit noise in the unit of x
 * (>= 0; 0 = use the drop only). cfg NULL = defaults. decayed may be NULL.
 * Returns REB_OK, REB_EINVAL (fs_hz, cfg field or noise_rms out of range, n shorter than one window,
 * a non-finite sample), REB_ENODATA (x is all zero). */
int reb_pulse_decay_time(const double *x, size_t n, double fs_hz, double noise_rms,
                         const reb_decay_config *cfg, double *decay_s, int *decayed);

/* ------------------------------------------------------------------------------------------------
 * Workshop: hits in a continuous recording (pulse_tools.c, docs/pulse.md)
 * ---------------------------------------------------------------------------------------------- */

typedef struct {
    double fs_hz;         /* sample rate in Hz, > 0 */
    double full_scale;    /* ADC range +/- full_scale in the unit of x; 0 (default) = unknown: the
                             fraction of range is then relative to the largest |x| of the recording
                             and saturation is judged by flat tops only */
    double env_window_s;  /* onset envelope: trailing RMS window in s, > 0; default 0.0005 */
    double threshold_db;  /* onset: envelope above the noise floor by this, dB, > 0; default 20 */
    double jump_db;       /* onset: envelope above the lagged local maximum by this, dB, > 0; default 6 */
    double lookback_s;    /* local maximum over [t - lookback_s, t - 2 env window], s > 0; default 0.03 */
    double refractory_s;  /* no new onset within this time after one, s >= 0; default 0.05 */
    size_t flat_run;      /* saturated when >= this many equal samples sit at the hit's max or min
                             (and |value| >= half the peak); >= 2; default 3 */
    reb_decay_config decay; /* decay time of each hit */
} reb_hit_config;

reb_hit_config reb_hit_config_default(double fs_hz);

typedef struct {
    size_t onset;       /* first sample of the hit */
    double onset_s;     /* onset / fs_hz */
    size_t end;         /* one past the hit's segment: the next onset, or n */
    double peak;        /* max |x| over [onset, end), unit of x (raw, DC included) */
    double fraction;    /* peak / full_scale (or / largest |x| of the recording) */
    int saturated;      /* 1: flat top of >= flat_run equal samples at an extreme, a sample at a
                           clipping rail of the recording (reb_recording_stats), or |x| >= full_scale */
    size_t longest_flat;/* longest run of equal samples at the hit's max or min */
    size_t at_rail;     /* samples of [onset, end) equal to a clipping rail (0 when none) */
    double decay_s;     /* decay time from the onset (of x - dc, noise_rms = the recording's floor) */
    int decayed;        /* 0: still above the threshold at `end` (decay_s = (end - onset) / fs_hz) */
    size_t distinct;    /* distinct sample values over [onset, onset + decay] (length(unique(x))) */
} reb_hit;

typedef struct {
    double dc;          /* median of the recording, subtracted before the envelope */
    double noise_rms;   /* noise floor: 10th percentile of the RMS of env-window blocks */
    double range;       /* full_scale, or the largest |x| when full_scale is 0 */
    double rail_hi, rail_lo;     /* largest and smallest sample of the recording */
    size_t rail_hi_count;        /* > 0: rail_hi is a clipping rail (pile-up): it occurs this many
                                    (>= 2) times, more often than the next smaller value,
                                    and rail_hi - dc is at least half the largest excursion from
                                    dc; 0: no rail */
    size_t rail_lo_count;        /* the same for rail_lo */
    int starts_in_hit;  /* 1: the first full envelope window is already above the onset threshold
                           (the recording starts inside a hit or its ringing); that hit is not
                           reported, since its onset and peak are not in the recording */
} reb_recording_stats;

/* Detect every hit of x[n]. Onset: the trailing-RMS envelope of x - dc crosses
 * max(noise_rms * 10^(threshold_db/20), lagged local maximum * 10^(jump_db/20)); the onset is the
 * first sample of that window whose |x - dc| reaches the threshold; then refractory_s of dead time.
 * The first reference is the first full envelope window, and no onset is looked for before it
 * lies 2 windows behind (3 windows - 1 sample, about 1.5 ms by default): a hit that begins inside
 * that first window has no history to rise from and is indistinguishable from a recording that
 * starts inside a hit; such a start is reported in stats->starts_in_hit, not as a hit.
 * Saturation also uses the recording's clipping rails (stats->rail_*_count, docs/pulse.md).
 * *hits: new array of *n_hits hits in time order (caller frees with free()); stats may be NULL.
 * Returns REB_OK, REB_EINVAL (cfg field, n < 2 envelope windows, non-finite sample), REB_ENOMEM,
 * REB_ENODATA ("no hit found": nothing rises above the threshold; *hits NULL, *n_hits 0). */
int reb_hits_find(const double *x, size_t n, const reb_hit_config *cfg, reb_hit **hits,
                  size_t *n_hits, reb_recording_stats *stats);

/* The hit that covers the largest fraction of the range without saturating (earliest on ties).
 * Returns REB_OK with *chosen its index, REB_ENODATA (n_hits 0, or every hit saturated). */
int reb_hits_choose(const reb_hit *hits, size_t n_hits, size_t *chosen);

/* Cut a pulse for hit h out of x[n] (sampled at fs_hz): from onset - round(pre_trigger_s fs_hz)
 * (clamped at 0) for round(length_s fs_hz) samples, or, with length_s = 0, to onset + decay_s.
 * dc is subtracted from every sample. *out new array (caller frees), *n_out samples.
 * Returns REB_OK, REB_EINVAL (negative or non-finite times), REB_ENOMEM, REB_ERANGE (the
 * recording ends, or the next hit starts, before the requested length). */
int reb_pulse_cut(const double *x, size_t n, double fs_hz, const reb_hit *h, double dc,
                  double pre_trigger_s, double length_s, double **out, size_t *n_out);

/* ------------------------------------------------------------------------------------------------
 * Pre-processing
 * ---------------------------------------------------------------------------------------------- */

/* Subtract the mean of x[0 .. n_ref) from all n samples (n_ref 0 or > n: the mean of all of x).
 * Returns the value subtracted. */
double reb_pulse_remove_dc(double *x, size_t n, size_t n_ref);

/* Exponential window from sample `from` on: x[i] *= end_level^((i - from) / (n - 1 - from)),
 * so the last sample is scaled by end_level (0 < end_level <= 1; 1 = no change). Samples before
 * `from` (the pre-trigger) are kept. Returns REB_OK or REB_EINVAL (end_level, from >= n). */
int reb_pulse_exp_window(double *x, size_t n, size_t from, double end_level);

/* H1 estimate of the impulse response from n_hits force/response segment pairs of n samples each
 * (force[k*n .. k*n+n), resp[k*n .. k*n+n), k < n_hits, already aligned at the hits):
 * H1(f) = S_fx / S_ff with S_fx = mean_k conj(F_k) X_k, S_ff = mean_k |F_k|^2 (FFTW r2c, length n).
 * Bins where S_ff < 1e-8 max S_ff (no excitation) are set to zero instead of dividing by noise.
 * Scaling: H1 is a ratio of unnormalised DFTs of equal length, i.e. the FRF in resp unit per force
 * unit, independent of the sample rate and of n (the DFT of h gives it back exactly).
 * h[n] = inverse FFT of H1 (c2r / n): the response to a one-sample unit force, in resp unit per
 * force unit; h * fs_hz is the continuous impulse response (per unit impulse, force unit x s). coherence (may be NULL) gets reb_spectrum-length n/2+1 values |S_fx|^2/(S_ff S_xx).
 * Returns REB_OK, REB_EINVAL (n < 2, n_hits 0, non-finite sample), REB_ENODATA (force all zero),
 * REB_ENOMEM, REB_EINTERNAL (FFTW plan). */
int reb_pulse_h1(const double *force, const double *resp, size_t n, size_t n_hits, double *h,
                 double *coherence);

/* ------------------------------------------------------------------------------------------------
 * Inspection: resonances of a (trimmed) pulse
 * ---------------------------------------------------------------------------------------------- */

typedef struct {
    double freq_hz;   /* bin frequency k fs_hz / n */
    double amplitude; /* one-sided amplitude (spectrum.h scaling, no window), unit of x */
    double level_db;  /* 20 log10(amplitude / largest peak): 0 dB for the strongest */
} reb_resonance;

/* Dominant resonances of x[n]: bins of the full-resolution one-sided amplitude spectrum (fs/n)
 * that are the largest within +/- max(half_width_hz, 3 fs/n) and at most floor_db below the
 * strongest, excluding DC and everything below 2 half-widths; strongest first, at most max_peaks.
 * half_width_hz > 0 (typ. 50), floor_db > 0 (typ. 30). out[max_peaks] owned by the caller.
 * Returns REB_OK (*n_found may be 0), REB_EINVAL, REB_ENOMEM, REB_EINTERNAL. */
int reb_pulse_resonances(const double *x, size_t n, double fs_hz, double half_width_hz,
                         double floor_db, reb_resonance *out, size_t max_peaks, size_t *n_found);

/* ------------------------------------------------------------------------------------------------
 * The whole selection in one call (`rebsim pulse select`, Sec. 2.2): find the hits, choose the
 * largest unsaturated one, cut it, optionally replace it by the H1 impulse response from a force
 * channel and apply an exponential window.
 * ---------------------------------------------------------------------------------------------- */

typedef struct {
    reb_hit_config hits;   /* onset detector and rating (hits.fs_hz: the recording's rate);
                              hits.full_scale the ADC range, 0 = unknown */
    unsigned adc_bits;     /* 2 .. 32: the samples are N-bit ADC codes and the range is the largest
                              positive code 2^(N-1) - 1, in the unit of the samples: raw integer
                              codes, or integer PCM audio read normalised to [-1, 1) (code / 2^(N-1));
                              a recording whose |x| never exceeds 1 is taken as normalised. Replaces
                              hits.full_scale (give one of the two). 0 (default) = not given */
    double pre_trigger_s;  /* kept before the onset in s, >= 0; default 0.0005 (0.5 ms) */
    double length_s;       /* pulse length in s, >= 0; 0 (default) = to the hit's decay time */
    int keep_dc;           /* 1: keep the recording's DC; 0 (default): subtract its median */
    double exp_end;        /* exponential window from the onset (the H1 response: from its first
                              sample) down to exp_end at the last sample, 0 < exp_end <= 1;
                              default 1 = no window (reb_pulse_exp_window) */
} reb_pulse_select_config;

/* The defaults above, with reb_hit_config_default(fs_hz). */
reb_pulse_select_config reb_pulse_select_config_default(double fs_hz);

/* What reb_pulse_select found. hits and pulse are owned (reb_pulse_selection_free). */
typedef struct {
    reb_hit *hits;             /* every hit, in time order */
    size_t n_hits;
    size_t chosen;             /* index of the chosen hit in hits */
    reb_recording_stats stats; /* of the recording */
    double full_scale;         /* the range used: hits.full_scale, the ADC's, or 0 = unknown */
    double *pulse;             /* the base pulse: the cut hit (DC removed unless keep_dc), or the
                                  H1 impulse response of the same length; exp window applied */
    size_t n_pulse;
    double start_s;            /* time in the recording of the cut's first sample: onset - pre-trigger
                                  (clamped at 0) */
    size_t h1_hits;            /* hits averaged into the H1 response; 0 without force */
} reb_pulse_selection;

/* Select the base pulse from x[n] (cfg->hits.fs_hz). force: NULL, or the force channel of the
 * hammer (n samples at the same rate): the pulse is then the H1 impulse response (reb_pulse_h1)
 * averaged over every unsaturated hit whose segment holds the pulse's length, force and response
 * each minus its median (the response's DC only without keep_dc).
 * out is filled (free with reb_pulse_selection_free; on failure all zero).
 * Returns REB_OK, REB_EINVAL (a config field out of range, naming it: pre_trigger_s, length_s,
 * exp_end, adc_bits, both full_scale and adc_bits), the codes of reb_hits_find (REB_ENODATA: no hit),
 * reb_hits_choose (REB_ENODATA: every hit saturated), reb_pulse_cut (REB_ERANGE: the recording or
 * the next hit ends before the requested length), reb_pulse_h1, REB_ENODATA (force: no unsaturated
 * hit holds the pulse's length before the next one), REB_ENOMEM. */
int reb_pulse_select(const double *x, size_t n, const double *force, const reb_pulse_select_config *cfg,
                     reb_pulse_selection *out);
/* Free what s owns and zero it. Accepts NULL. */
void reb_pulse_selection_free(reb_pulse_selection *s);

/* ------------------------------------------------------------------------------------------------
 * Inspection at several trimmed lengths (`rebsim pulse inspect`, Sec. 2.2 / Fig. 6): the pulse
 * trimmed from its start to each length, its own DC removed, optionally exponentially windowed,
 * its dominant resonances (reb_pulse_resonances), and their agreement with those of the longest
 * length: a resonance agrees when it lies within max(its resolution, the longest's) of one of the
 * longest length's resonances. 1/length is the highest characteristic frequency a pulse of that
 * length supports (one pulse per impact period).
 * ---------------------------------------------------------------------------------------------- */

typedef struct {
    const double *lengths_s; /* trimmed lengths in s, each > 0 (borrowed); default a static
                                {0.5, 0.2, 0.05, 0.01} (the paper's) */
    size_t n_lengths;        /* >= 1; default 4 */
    size_t max_peaks;        /* resonances per length, 1 .. 1000; default 8 */
    double half_width_hz;    /* a resonance is the largest bin within +/- this, > 0; default 50 */
    double floor_db;         /* ignore peaks more than this below the strongest, > 0; default 30 */
    double exp_end;          /* exponential window from 1 to exp_end over each trimmed length,
                                0 < exp_end <= 1; default 1 = none */
} reb_pulse_inspect_config;

reb_pulse_inspect_config reb_pulse_inspect_config_default(void);

/* One trimmed length. */
typedef struct {
    double length_s;              /* as requested */
    size_t samples;               /* round(length_s fs_hz) */
    double resolution_hz;         /* fs_hz / samples */
    double max_characteristic_hz; /* 1 / length_s */
    double *x;                    /* the trimmed pulse as analysed (DC removed, windowed), samples */
    reb_resonance *resonances;    /* strongest first */
    size_t n_resonances;
    int *agrees;                  /* per resonance: 1 = agrees with the longest length */
    size_t n_agree;               /* how many agree */
} reb_pulse_trim;

typedef struct {
    reb_pulse_trim *trims; /* one per length, in the order given */
    size_t n_trims;
    size_t reference;      /* index of the longest length (the first of equal ones) */
} reb_pulse_inspection;

/* Inspect x[n] at fs_hz (cfg NULL = defaults). out is filled (free with
 * reb_pulse_inspection_free; on failure all zero). Returns REB_OK, REB_EINVAL (fs_hz, a config
 * field, naming it), REB_ERANGE ("the pulse is X s, shorter than the requested length Y s"), the
 * codes of reb_pulse_resonances, REB_ENOMEM. */
int reb_pulse_inspect(const double *x, size_t n, double fs_hz, const reb_pulse_inspect_config *cfg,
                      reb_pulse_inspection *out);
/* Free what r owns and zero it. Accepts NULL. */
void reb_pulse_inspection_free(reb_pulse_inspection *r);

#ifdef __cplusplus
}
#endif
#endif
