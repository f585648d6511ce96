/* rebsim: fault-class evidence from an envelope spectrum (Hz) or an envelope order spectrum, and the
 * verdict "outer race", "inner race", "rolling element", "cage" or "no fault found".
 * The reasoning, the null distributions and their calibration: docs/diagnose.md.
 *
 * ---- A comb and its score ----
 * A fault shows as a family of lines ("comb") in the envelope spectrum amp[n_bins] (bin k at k df,
 * axis in Hz or in orders; any amplitude scaling): members at
 *     c_m(eps) = h f1 (1 + eps) + s f_mod,    h = 1..harmonics, s = -sidebands..sidebands,
 * f1 the fault frequency (order x shaft rate), f_mod the modulation (shaft rate for the inner race,
 * cage rate for a rolling element), eps a slip common to the whole comb, |eps| <= tol_rel.
 * 1. Masks. Bins within max(shaft_mask_bins, shaft_tol_rel k fr) bins of a shaft harmonic k fr
 *    (k >= 1, fr = shaft_rate) are not used anywhere: shaft-rate lines come from imbalance,
 *    misalignment and the motor, not from the bearing, and would otherwise answer for any comb that
 *    passes near them (FTF x 5 = 1.99 shaft orders). Only bins in [f_min, f_max] are used.
 * 2. Members. A member takes part when its whole slip range [c_m(-tol) - w df, c_m(+tol) + w df]
 *    (w = tol_bins) lies in [f_min, f_max]; M = the number of members taking part.
 * 3. Floor. Each member's local noise floor is the median (the lower one of an even count) of amp
 *    over the n_f bins within W = max(floor_rel f1, floor_bins df / 2) of its nominal position
 *    c_m(0), leaving out masked bins and the slip ranges of every member (n_f >= 16, else the member
 *    does not take part).
 * 4. Line evidence. Member m, searched over K unmasked bins (step 6), reads a_m = the largest amp
 *    there, r_m = a_m / floor_m, and its p-value under the noise model: away from lines the bins of
 *    an envelope spectrum are Rayleigh distributed (the DFT of a stationary envelope is complex
 *    Gaussian), for which P(a > t median) = 2^(-t^2); with the median itself estimated from n_f bins
 *    (its CDF value is a Beta order statistic) exactly
 *        p_m = sum_{i=1..K} (-1)^(i+1) C(K, i) E[V^(i r_m^2)],   V ~ Beta(n_f - j + 1, j),
 *    j the median's rank (-> 1 - (1 - 2^(-r^2))^K for large n_f). L_m = -ln p_m is then Exp(1)
 *    distributed for every member, independently.
 * 5. Comb statistic: T = sum_m L_m - max_m L_m, the evidence WITHOUT the strongest line: no single
 *    line, however strong (an electrical line, a structural resonance, a line of the other
 *    bearing), makes a diagnosis; a fault needs at least two members at one common slip.
 *    Under the noise model T is the sum of M - 1 independent exponentials of rates
 *    (M - i + 1) / (M - i), i = 1..M - 1 (Renyi's representation of order statistics); its survival
 *    function Q_M(T) is computed exactly (uniformisation of the phase-type chain; beyond T = 2000
 *    its exponential tail C e^(-M T / (M - 1))).
 * 6. Slip search in cells. The bins the top member (the highest harmonic, which the slip moves
 *    most) can take over [-tol, +tol], +- w bins, are cut into N cells of 2 w + 1 bins; a cell is
 *    the interval of slips that keeps the top member in its bins, and in a cell each member is
 *    searched over the bins whose centres lie within half a bin of the positions those slips give
 *    it (K <= 2 w + 2 bins; a zeroth-harmonic member, which does not slip: +- w bins). T_c of each
 *    cell; T_max the largest, eps_hat the centre of its cell. Every T_c has the null Q_M exactly,
 *    so by Bonferroni over the cells (valid whatever their dependence)
 *        P = min(1, N Q_M(T_max)),     score = -log10 P  (>= 0, "decades of evidence"):
 *    for independent Rayleigh bins an upper bound of the probability that noise alone scores this
 *    high. Measured on Gaussian noise through the envelope chain (test_diagnose, docs/diagnose.md)
 *    the rates of a score above 1, 2, 3 and of a verdict lie at or below 10^-1, 10^-2, 10^-3 and
 *    alpha within the Monte-Carlo error. M < 2 gives score 0.
 *
 * ---- Classes and verdict ----
 * With the bearing's orders (bearing.h) and the shaft rate fr in axis units:
 *    outer: f1 = BPFO fr, no sidebands;          inner: f1 = BPFI fr, sidebands at +-fr;
 *    ball:  f1 = BSF fr (2 x BSF at h = 2), sidebands at +-FTF fr and the cage rate FTF fr itself
 *           (a defective element enters and leaves the load zone at the cage rate);
 *    cage:  f1 = FTF fr, none.
 * A class with M >= 2 is "tested". The threshold is S* = -log10(alpha / n_tested) (Bonferroni over
 * the tested classes: the probability that a record of noise alone gets any verdict is at most
 * alpha). The verdict is the tested class of the largest score if that score exceeds S*, else
 * "no fault found" (REB_DIAG_NONE).
 *
 * Object: create sizes the masks and scratch for n_bins (no allocation in execute); one object per
 * thread. The library never prints.
 *
 * Copyright (C) 2026 the rebsim authors. SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_DIAGNOSE_H
#define REBSIM_DIAGNOSE_H

#include <stddef.h>

#include "rebsim/bearing.h"
#include "rebsim/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define REB_DIAG_MAX_HARMONICS 12u
#define REB_DIAG_MAX_WINDOW 3u
#define REB_DIAG_MAX_SIDEBANDS 2u
#define REB_DIAG_MAX_LINES (REB_DIAG_MAX_HARMONICS * (2u * REB_DIAG_MAX_SIDEBANDS + 1u) + REB_DIAG_MAX_SIDEBANDS)

typedef struct {
    double shaft_rate;     /* shaft rate in the axis unit: the shaft speed in Hz for a Hz spectrum, 1
                              for an order spectrum; > 0 (also sets f_mod of inner and ball) */
    double tol_rel;        /* slip range, relative; 0 <= tol_rel < 0.2; default 0.02 (rolling elements
                              slip by 1-2 %) */
    unsigned tol_bins;     /* w: slip cells of 2 w + 1 bins of the top member, zeroth-harmonic windows
                              +- w bins; 0..REB_DIAG_MAX_WINDOW; default 1 */
    double shaft_tol_rel;  /* shaft-harmonic mask half-width, relative to k fr; >= 0; default 0.002 */
    unsigned shaft_mask_bins; /* ... and at least this many bins; default 1 */
    double floor_rel;      /* floor half-width relative to f1; > 0; default 0.25 */
    unsigned floor_bins;   /* ... and at least floor_bins / 2 bins each side; >= 16; default 100 */
    double f_min, f_max;   /* usable axis range; f_min default 0 (= 2 bins), f_max 0 (= last bin) */
    unsigned harmonics;    /* classes: harmonics per comb, 1..REB_DIAG_MAX_HARMONICS; default 5 */
    unsigned sidebands;    /* classes: sidebands each side for inner and ball, 0..2; default 1 */
    double alpha;          /* classes: family-wise false-alarm probability, 0 < alpha < 1; default 0.01 */
} reb_diag_config;

/* Defaults above for a spectrum whose shaft rate is shaft_rate (axis units). */
reb_diag_config reb_diag_config_default(double shaft_rate);

/* One comb: members h f1 (1 + eps) + s f_mod. */
typedef struct {
    double f1;             /* fundamental in axis units, > 0 */
    unsigned harmonics;    /* 1..REB_DIAG_MAX_HARMONICS */
    double f_mod;          /* sideband spacing in axis units, >= 0 (ignored without sidebands) */
    unsigned sidebands;    /* 0..REB_DIAG_MAX_SIDEBANDS */
    int zeroth;            /* 1: also the sidebands of the zeroth harmonic, s f_mod for s = 1..sidebands
                              (the modulation rate itself: no slip); 0: none */
} reb_diag_comb;

/* One member at the comb's best slip. */
typedef struct {
    unsigned harmonic;     /* h */
    int sideband;          /* s */
    double position;       /* c_m(eps_hat), axis units */
    double f_found;        /* bin of the largest amp searched in the best cell, axis units */
    double amplitude;      /* a_m */
    double floor;          /* the member's median floor */
    double ratio;          /* r_m = a_m / floor */
    double log10_p;        /* log10 p_m (<= 0) */
} reb_diag_line;

typedef struct {
    double score;          /* -log10 P, >= 0 */
    double log10_p;        /* log10 P (<= 0) */
    double slip;           /* eps_hat, the centre of the best cell (0 when M < 2) */
    double statistic;      /* T_max */
    size_t n_members;      /* M */
    size_t n_slips;        /* N, the slip cells */
    size_t n_lines;        /* = M: lines[] in comb order (h, then s) */
    reb_diag_line lines[REB_DIAG_MAX_LINES];
} reb_diag_comb_result;

typedef enum { REB_DIAG_OUTER = 0, REB_DIAG_INNER, REB_DIAG_BALL, REB_DIAG_CAGE, REB_DIAG_NCLASSES } reb_diag_class;
#define REB_DIAG_NONE (-1)

typedef struct {
    reb_diag_comb comb[REB_DIAG_NCLASSES];         /* the combs used */
    reb_diag_comb_result cls[REB_DIAG_NCLASSES];
    int tested[REB_DIAG_NCLASSES];                 /* 1 when M >= 2 */
    size_t n_tested;
    double threshold;      /* S*; +inf when nothing could be tested */
    int verdict;           /* a reb_diag_class or REB_DIAG_NONE */
    int best;              /* class of the largest score (even below the threshold), or REB_DIAG_NONE */
} reb_diag_report;

/* "outer", "inner", "ball", "cage"; "none" for REB_DIAG_NONE; NULL otherwise. */
const char *reb_diag_class_name(int c);
/* A human name: "outer race", "inner race", "rolling element", "cage", "no fault found". */
const char *reb_diag_class_label(int c);

typedef struct reb_diag reb_diag;

/* For spectra of n_bins bins (>= 8) spaced df (> 0, axis units). Returns REB_OK, REB_EINVAL (a
 * field out of range, named), REB_ENOMEM. */
int reb_diag_create(reb_diag **out, size_t n_bins, double df, const reb_diag_config *cfg);
void reb_diag_destroy(reb_diag *d); /* accepts NULL */

/* Score one comb on amp[n_bins] (caller-owned, finite, >= 0). Returns REB_OK, REB_EINVAL (a comb
 * field out of range, a negative or non-finite amplitude: its bin named). Does not allocate. */
int reb_diag_comb_score(reb_diag *d, const double *amp, const reb_diag_comb *comb, reb_diag_comb_result *res);

/* The four classes of a bearing (orders: bearing.h) and the verdict. Same codes, plus REB_EINVAL
 * for an order that is not finite and > 0. */
int reb_diag_execute(reb_diag *d, const double *amp, const reb_bearing_orders *orders, reb_diag_report *rep);

/* The survival function of step 5: ln Q_M(T) = ln P(sum of M iid Exp(1) minus their max > T)
 * (0 for M < 2 or T <= 0). Exposed for tests and docs. */
double reb_diag_log_sf(double t, size_t m);

#ifdef __cplusplus
}
#endif
#endif
