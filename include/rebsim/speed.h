/* rebsim: instantaneous shaft-speed profiles (Sec. 2.3 of Jablonski 2022, "generalised FM").
 *
 * A profile gives the shaft speed f(t) in Hz and the integrated shaft angle
 * theta(t) = integral_0^t f(u) du in revolutions, both exact: analytic for the synthetic
 * families, the exact integral of the interpolant for a tabulated profile.
 * Speeds are never negative or NaN; a speed of zero is allowed (the shaft is stopped).
 *
 * SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_SPEED_H
#define REBSIM_SPEED_H

#include <stddef.h>
#include <stdint.h>

#include "rebsim/error.h" /* REB_OK, REB_E*, reb_last_error() */

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    REB_SPEED_CONSTANT = 0, /* f(t) = shaft_hz */
    REB_SPEED_SINE,         /* f(t) = shaft_hz + fm_amp_hz * sin(2 pi fm_rate_hz t + fm_phase_rad) */
    REB_SPEED_RAMP,         /* start_hz until ramp_start_s, linear to end_hz over ramp_s, then end_hz */
    REB_SPEED_RANDOM,       /* smooth band-limited Gaussian around shaft_hz, within [random_min_hz, random_max_hz] */
    REB_SPEED_TABLE         /* (time, speed) rows, interpolated */
} reb_speed_kind;
/* REB_SPEED_RANDOM: f(t) = shaft_hz + c * sum_{j<64} a_j sin(2 pi nu_j t + phi_j), with nu_j uniform
 * in (0, random_bw_hz], a_j ~ N(0, 1/64), phi_j uniform in [0, 2 pi), all drawn from gsl_rng_mt19937
 * seeded with random_seed. c >= 0 is the largest scale for which the extremes of the sum over
 * [0, duration] (located on a grid of 40 points per 1/random_bw_hz, widened by the grid's
 * interpolation bound h^2/8 max|g''|) fit [random_min_hz, random_max_hz]; the bound is therefore
 * guaranteed, and one side usually comes within a few percent of its limit. The angle is the
 * analytic integral.
 * REB_SPEED_TABLE: monotone interpolation is GSL's Steffen cubic (no new extrema between rows);
 * with only 2 rows it is the straight line. The angle is the exact integral of the interpolant
 * (gsl_interp_eval_integ), plus v_first (t - t_first) / v_last (t - t_last) outside the rows when
 * hold_ends is set. */

typedef enum {
    REB_INTERP_MONOTONE = 0, /* monotone cubic (Steffen): no overshoot between rows */
    REB_INTERP_LINEAR
} reb_interp;

typedef struct {
    reb_speed_kind kind;
    double shaft_hz;       /* constant, sine (nominal), random (mean); paper: 1000 rpm = 16.667 Hz */
    double fm_amp_hz;      /* sine: FM amplitude in Hz (the paper's FM_factor, 5.5) */
    double fm_rate_hz;     /* sine: modulation rate in Hz (paper: 1) */
    double fm_phase_rad;   /* sine: phase of the modulation at t = 0 */
    double start_hz;       /* ramp: speed before and at ramp_start_s */
    double end_hz;         /* ramp: speed at and after ramp_start_s + ramp_s */
    double ramp_start_s;   /* ramp: when the ramp begins */
    double ramp_s;         /* ramp: its length in s; 0 = to the end of the signal */
    double random_min_hz;  /* random: lower bound of the speed */
    double random_max_hz;  /* random: upper bound of the speed */
    double random_bw_hz;   /* random: highest frequency content of the speed fluctuation */
    uint64_t random_seed;  /* random: generator seed */
    const double *table_t_s;  /* table: row times in s, strictly increasing (borrowed) */
    const double *table_hz;   /* table: shaft speed in Hz at each row, >= 0 (borrowed) */
    size_t table_n;           /* table: number of rows, >= 2 */
    reb_interp interp;        /* table: interpolation between rows */
    int hold_ends;            /* table: 1 = hold the first/last value outside the rows; 0 = error */
} reb_speed_config;

typedef struct reb_speed reb_speed;

/* A created profile is read-only: every query below may run concurrently from several threads. */

/* The paper's profile: REB_SPEED_SINE, shaft_hz 1000/60 Hz, fm_amp_hz 5.5, fm_rate_hz 1, phase 0.
 * The other families' fields get usable values too (ramp and random around 1000/60 Hz, random
 * range +/- 5.5 Hz, random_bw_hz 2, random_seed 1, table empty, REB_INTERP_MONOTONE, hold_ends 0). */
reb_speed_config reb_speed_config_default(void);

/* Build a profile valid on [0, duration_s] (duration_s > 0). Table rows are copied: the caller
 * keeps ownership of cfg->table_t_s / table_hz.
 * Returns REB_OK, REB_EINVAL (negative/NaN/infinite speed or time in a table, naming the row;
 * non-increasing times; fewer than 2 rows; sine with fm_amp_hz > shaft_hz (the speed would go
 * negative), fm_amp_hz < 0 or fm_rate_hz <= 0; ramp with negative speeds or times, or ramp_s = 0
 * with ramp_start_s >= duration_s; random without min <= shaft_hz <= max or with random_bw_hz <= 0;
 * unknown kind or interp; duration_s <= 0 or NaN), REB_ERANGE (table does not span [0, duration_s]
 * and hold_ends is 0), REB_ENOMEM, REB_EINTERNAL (GSL's table interpolator failed to initialise).
 * On failure *out is NULL and reb_last_error() names the field. */
int reb_speed_create(reb_speed **out, const reb_speed_config *cfg, double duration_s);
/* Accepts NULL. */
void reb_speed_destroy(reb_speed *s);

/* Bounds of the speed a profile config can take (the config need not be created; a table's rows
 * are read through its pointers, 0 rows give 0): constant shaft_hz; sine shaft_hz +/- |fm_amp_hz|
 * (the lower one at least 0); ramp max/min(start_hz, end_hz); random random_max_hz/random_min_hz;
 * table the largest/smallest row. In Hz. */
double reb_speed_config_max_hz(const reb_speed_config *cfg);
double reb_speed_config_min_hz(const reb_speed_config *cfg);

/* Shaft speed in Hz at t_s. Defined on [0, duration]; the synthetic families are evaluated by
 * their formula anywhere, a table is clamped to its rows' span (held values) outside it. */
double reb_speed_hz(const reb_speed *s, double t_s);
/* Shaft angle in revolutions integrated from 0 to t_s (exact, see above). Non-decreasing in t_s. */
double reb_speed_angle_rev(const reb_speed *s, double t_s);
/* Mean shaft speed in Hz over [0, duration] (= angle(duration) / duration). */
double reb_speed_mean_hz(const reb_speed *s);
/* The duration_s given to reb_speed_create. */
double reb_speed_duration_s(const reb_speed *s);
/* Earliest t in [t_from_s, duration] with angle(t) >= angle_rev, to within 1e-12 s (or 8 ulp of t
 * when that is larger, t > 560 s), found by geometric bracketing and Newton's method safeguarded
 * by bisection (the angle is monotone, its derivative is the speed). Returns t_from_s itself when
 * the angle is already reached there. Stopped stretches (speed 0) are skipped correctly.
 * REB_OK with *t_s set; REB_ERANGE when the shaft does not reach that angle by the end of the
 * profile; REB_EINVAL when angle_rev or t_from_s is NaN. */
int reb_speed_time_at_angle(const reb_speed *s, double angle_rev, double t_from_s, double *t_s);
/* Fill speed_hz[i] = f(t0_s + i / fs_hz) in Hz for i < n (fs_hz > 0; caller's buffer of n). */
void reb_speed_sample(const reb_speed *s, double t0_s, double fs_hz, double *speed_hz, size_t n);

#ifdef __cplusplus
}
#endif
#endif
