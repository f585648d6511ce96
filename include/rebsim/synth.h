/* rebsim: the hybrid signal generator (Sec. 2 of Jablonski 2022).
 *
 * The signal is the concatenation of base-pulse copies, one per impact (impacts.h), each scaled
 * by an amplitude (Sec. 2.4), plus optional noise and background. Equations: docs/model.md.
 *
 * Pulse modes (Sec. 2.3):
 *  - REB_PULSE_PAPER: the pulse of impact i is the base pulse trimmed to the samples from its own
 *    start s_i = round(t_i fs) up to the start of impact i+1 (zero-padded when the base pulse is
 *    shorter): y[s_i + m] = a_i p[m] for m < min(n_pulse, s_{i+1} - s_i), 0 for the rest of the
 *    segment. Starts are rounded from each impact's exact time, so rounding never accumulates.
 *    Segments tile the signal. Before the first impact's start the signal is 0 (no tail of an
 *    earlier, unsimulated impact); the last segment runs to the end of the signal. Two impacts
 *    rounding to the same sample: the earlier gets an empty segment.
 *  - REB_PULSE_OVERLAP: y[j] = sum_i a_i p[j - s_i] over all i with 0 <= j - s_i < n_pulse: each
 *    pulse keeps its whole decay and adds onto the following ones, as a lightly damped housing
 *    does (an n_pulse ring buffer carries the tails across blocks).
 *
 * Amplitude (Sec. 2.4): REB_AMP_FRF scales pulse i by H(f_i) / H(f_mean), H the one-sided
 * amplitude spectrum of the full-length base pulse (FFTW r2c of n = n_pulse points; scaling
 * H_k = |X_k| 2/n for 0 < k < n/2, |X_k| / n at DC and at Nyquist (n even), so a unit sine on a
 * bin reads 1.0), bins k fs/n (2 Hz for 0.5 s), interpolated linearly (gsl_interp_linear) at the
 * shaft speed f_i = f(t_i) of impact i, speeds above Nyquist held at the last bin; f_mean is the
 * profile's mean speed, so the amplitude is exactly 1 at the mean speed. REB_AMP_NONE: 1.
 * REB_AMP_POWER: (f_i / f_mean)^amp_power. Then, optionally (theta = shaft angle in rev at t_i):
 *   a_i *= 1 - load_zone_depth (1 - cos(2 pi theta)) / 2              (inner-race load zone)
 *   a_i *= 1 - cage_mod_depth (1 - cos(2 pi cage_order theta)) / 2    (rolling element, cage rate)
 *   a_i *= max(0, 1 + amp_scatter e_i), e_i ~ N(0,1)                  (random scatter)
 *
 * Noise: y += N(0, P_ref 10^(-snr_db/10)) per sample (gsl_ran_gaussian_ziggurat). A stream cannot
 * measure its clean power in advance, so P_ref is the model's expected clean power:
 *   P_ref = 1/(T fs) * integral_0^T order f(t) A(f(t))^2 E(L(t)) dt * M_lz * M_cage * M_sc
 * (midpoint rule, step T / clamp(ceil(T / 5 ms), 1000, 2e6)), with A the amplitude law above,
 * E(L) = sum_{m<L} p[m]^2 the energy of the base-pulse prefix of L samples (linear in a fractional
 * last sample; the whole pulse when L >= n_pulse), L(t) = fs / (order f(t)) the local impact period
 * in paper mode and n_pulse in overlap mode (incoherent sum: where successive pulses overlap
 * coherently the measured SNR differs), M = (1 - d/2)^2 + d^2/8 for each modulation depth d
 * (uniform angle), M_sc = E[max(0, 1 + s e)^2] = Q(-1/s)(1 + s^2) + s phi(-1/s). Background is not
 * part of P_ref.
 *
 * Random streams: jitter from impacts.seed; noise from gsl_rng_mt19937 seeded with noise_seed;
 * amplitude scatter from a second mt19937 seeded with noise_seed ^ 0x9E3779B97F4A7C15 (so the
 * clean part does not depend on whether noise is added). The same config gives bit-identical
 * output, whatever the block sizes of the stream.
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_SYNTH_H
#define REBSIM_SYNTH_H

#include <stddef.h>
#include <stdint.h>
#include "rebsim/impacts.h"
#include "rebsim/speed.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { REB_PULSE_PAPER = 0, REB_PULSE_OVERLAP } reb_pulse_mode;
typedef enum { REB_AMP_FRF = 0, REB_AMP_NONE, REB_AMP_POWER } reb_amp_mode;

typedef struct {
    double fs_hz;          /* output rate in Hz (finite > 0); paper 25000 */
    double duration_s;     /* signal length in s (finite > 0); paper 1 */
    reb_impacts_config impacts; /* order 4.88, jitter 0.02, start phase 0, seed */
    reb_speed_config speed;     /* paper: 1000 rpm +/- 5.5 Hz at 1 Hz (table rows borrowed until create) */
    reb_pulse_mode mode;
    reb_amp_mode amp;
    double amp_power;      /* REB_AMP_POWER: amplitude (f_i / f_mean)^amp_power; finite; default 1 */
    double load_zone_depth; /* inner race: amplitude *= 1 - depth * (1 - cos(2 pi shaft angle)) / 2; [0, 1], 0 = off */
    double cage_mod_depth;  /* rolling element: amplitude *= 1 - depth * (1 - cos(2 pi cage angle)) / 2; [0, 1] */
    double cage_order;      /* cage rotation order (FTF / shaft), > 0 when cage_mod_depth > 0; default 0.4 */
    double amp_scatter;     /* random amplitude scatter: amplitude *= max(0, 1 + amp_scatter * e); >= 0 */
    double snr_db;          /* Gaussian noise at this SNR relative to P_ref (see above); NAN = none */
    double background_gain; /* gain applied to the background signal (see reb_synth_set_background); finite */
    uint64_t noise_seed;    /* seed of the noise and amplitude-scatter generators */
} reb_gen_config;

/* The paper's reference case: 25 kHz, 1 s, 1000 rpm +/- 5.5 Hz at 1 Hz, BPFO 4.88, 2 % jitter,
 * start phase 0, paper pulse mode, FRF amplitude (amp_power 1), no modulation or scatter
 * (cage_order 0.4), no noise (snr_db NAN), background_gain 1, seeds 1. */
reb_gen_config reb_gen_config_default(void);

/* Check every field; REB_OK, or REB_EINVAL / REB_ERANGE (speed table span) with the offending
 * field named in reb_last_error(): fs_hz or duration_s not finite > 0, duration_s * fs_hz rounding
 * to 0 samples or above 2^53, the impacts and speed fields (see impacts.h, speed.h), an impact rate
 * order x highest shaft speed above fs_hz / 2 (every impact interval spans at least two samples;
 * the highest speed: shaft_hz (constant), shaft_hz + |fm_amp_hz| (sine), max(start_hz, end_hz)
 * (ramp), random_max_hz, the table's largest row), a speed fluctuation above fs_hz / 2 (sine
 * fm_rate_hz with fm_amp_hz != 0, random_bw_hz with max > min), unknown mode
 * or amp, amp_power outside [-20, 20], a depth outside [0, 1], cage_order <= 0 with cage
 * modulation, amp_scatter outside [0, 100], snr_db outside [-200, 400] dB (NAN = no noise),
 * |background_gain| above 1e9 (within these ranges no setting overflows the signal). */
int reb_gen_config_validate(const reb_gen_config *cfg);

typedef struct reb_synth reb_synth;

/* Create a generator. pulse[n_pulse] is the base pulse at cfg->fs_hz (copied; n_pulse >= 1, >= 2
 * for REB_AMP_FRF, finite samples). Allocates everything the stream needs (O(n_pulse) memory).
 * Returns REB_OK, REB_EINVAL (config, see reb_gen_config_validate; empty or non-finite pulse; FRF
 * zero at the mean speed; power law with mean speed 0; snr_db with a clean power of 0; a signal
 * that could exceed 1e300: pulse peak x the largest amplitude over the speed range x (1 + 10
 * amp_scatter) x the pulses that can overlap, plus 20 noise standard deviations),
 * REB_ERANGE (speed table span), REB_ENOMEM, REB_EINTERNAL (FFTW planning). */
int reb_synth_create(reb_synth **out, const reb_gen_config *cfg, const double *pulse, size_t n_pulse);
/* Accepts NULL. */
void reb_synth_destroy(reb_synth *s);

/* Total number of output samples: round(duration_s * fs_hz). */
size_t reb_synth_length(const reb_synth *s);

/* Optional recorded background (healthy machine) at cfg->fs_hz, added times background_gain and
 * repeated when shorter than the signal: y[j] += gain * bg[j mod n]. Copied; a second call
 * replaces the first. Call before the first block. REB_OK, REB_EINVAL (after the first block,
 * NULL or empty, a non-finite sample named, gain x its peak overflowing the signal), REB_ENOMEM. */
int reb_synth_set_background(reb_synth *s, const double *bg, size_t n);

/* Streaming: produce the next block of at most n_max samples. Any of the output arrays may be
 * NULL (caller's buffers of n_max samples). signal = the hybrid signal; marker = 1.0 at each pulse
 * start, else 0.0; speed_hz = shaft speed in Hz at sample j, f(j / fs) (sine and random families:
 * exact sin/cos every 256 absolute samples and rotations in between, within 1e-12 relative of
 * reb_speed_hz).
 * Impacts whose pulse starts inside the block are written to impacts[] (capacity n_impacts_max;
 * NULL = not wanted) with period_s = t_{i+1} - t_i (the next impact may lie past the end; NAN when
 * the shaft never gets there). When impacts[] is full the block ends early, before the sample of
 * the impact that does not fit (*n_out < n_max; continue with the next call); REB_ERANGE only when
 * not even the first sample fits (n_impacts_max 0). A block of n samples holds at most n impacts
 * unless several impacts round to one sample.
 * *n_out = samples produced (0 at the end, or when n_max is 0), *n_impacts_out = impacts written.
 * Blocks of any size give the same concatenated output, bit for bit. Does not allocate. */
int reb_synth_next(reb_synth *s, double *signal, double *marker, double *speed_hz, size_t n_max,
                   reb_impact *impacts, size_t n_impacts_max, size_t *n_out, size_t *n_impacts_out);

/* Whole signal at once into caller buffers of reb_synth_length() samples (any may be NULL), on a
 * generator that has not streamed yet (else REB_EINVAL). When more impacts occur than
 * n_impacts_max, the signal is still complete, the first n_impacts_max impacts are written and
 * REB_ERANGE is returned. */
int reb_synth_run(reb_synth *s, double *signal, double *marker, double *speed_hz,
                  reb_impact *impacts, size_t n_impacts_max, size_t *n_impacts_out);

/* The FRF characteristic used for REB_AMP_FRF: one-sided amplitude spectrum of the full base
 * pulse (scaling above), bins k * fs/n_pulse, k < n_bins = n_pulse/2 + 1. Borrowed pointer valid
 * for the object's life. n_bins, df_hz may be NULL. */
const double *reb_synth_frf(const reb_synth *s, size_t *n_bins, double *df_hz);
/* The amplitude the model gives an impact at shaft speed shaft_hz (before load-zone, cage and
 * scatter): 1.0 exactly at the mean speed for REB_AMP_FRF and REB_AMP_POWER. */
double reb_synth_amplitude_at(const reb_synth *s, double shaft_hz);
/* The generator's speed profile (borrowed, valid for the object's life). */
const reb_speed *reb_synth_speed(const reb_synth *s);
/* P_ref, the model's clean signal power per sample (see above); 0 when snr_db is NAN. */
double reb_synth_reference_power(const reb_synth *s);
/* Variance of the added noise per sample, P_ref 10^(-snr_db/10); 0 when snr_db is NAN. */
double reb_synth_noise_power(const reb_synth *s);

#ifdef __cplusplus
}
#endif
#endif
