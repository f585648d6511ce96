/* rebsim: method evaluation - Monte-Carlo detection curves of diagnostic pipelines on the hybrid
 * model (docs/diagnose.md, "What the evaluation measures").
 *
 * A JSON spec names the model's parameters (those of a dataset spec, docs/dataset.md), a grid over
 * some of them (SNR, speed fluctuation, jitter, fault order, pulse, ...), a number N of seeded
 * repetitions per grid point, and one or more detection pipelines (band fixed or chosen by the
 * kurtogram, with or without pre-whitening, with or without order tracking). For every grid point
 * it generates N faulty examples and N healthy ones (the same parameters at severity 0: noise, or a
 * recorded background, at exactly the level the faulty example's noise has), runs every pipeline
 * on each (the library's analysis pipeline, analysis.h) and takes as detection statistic the
 * score of the fault's comb (diagnose.h: -log10 of its false-alarm probability). With the decision
 * threshold S* = -log10(alpha):
 *     Pd  = share of the faulty examples with score > S*,   Pfa = the same for the healthy ones,
 * each with its Monte-Carlo standard error sqrt(p (1 - p) / N) and 95 % Wilson interval; at one
 * grid point the ROC curve (Pd against Pfa over every threshold) and its area.
 *
 * Examples: the generated dataset spec (reb_eval_spec_dataset) has two classes of N P examples
 * each, P the grid points: "fault" (examples 0 .. N P - 1) and "healthy" (N P .. 2 N P - 1); local
 * example j of a class is grid point g = j mod P (the dataset's grid order: the first parameter of
 * its table varies fastest) and repetition j / P. Example i is drawn from the dataset seed of i
 * (dataset.h), so every number is the same at any thread count and after a resume.
 *
 * Output folder: spec.json (the canonical spec: a rerun or --resume into the folder must match it)
 * and chunk files eval-CCCCCC.csv (examples [C M, (C+1) M), M = chunk_examples; written to a
 * temporary and renamed, so a chunk file that exists is complete) with one row per example:
 * example, class (0 fault, 1 healthy), grid, repetition, seed, and per pipeline NAME_score,
 * NAME_slip, NAME_band_lo_hz, NAME_band_hi_hz (the band demodulated), NAME_kurtosis (of the chosen
 * band, NaN for a fixed band). The aggregate (reb_eval_results_load) is computed from those files.
 *
 * Copyright (C) 2026 the rebsim authors. SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_EVALUATE_H
#define REBSIM_EVALUATE_H

#include <stddef.h>

#include "rebsim/dataset.h"
#include "rebsim/error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define REB_EVAL_MAX_PIPELINES 8
#define REB_EVAL_MAX_GRID_PARAMS 8

typedef struct reb_eval_spec reb_eval_spec;

/* Parse a spec (keys: docs/diagnose.md; unknown keys, empty grids and values out of range are
 * errors naming the key: "spec: grid.snr_db: -500 is outside [-200, 400]"). base_dir: folder of
 * relative file names (NULL = current). Returns REB_OK, REB_EINVAL, REB_EFORMAT (not JSON: line
 * and column), REB_ENOMEM. */
int reb_eval_spec_parse(reb_eval_spec **out, const char *json_text, const char *base_dir);
/* Read and parse a spec file (relative names against its folder). Also REB_EIO. */
int reb_eval_spec_load(reb_eval_spec **out, const char *path);
void reb_eval_spec_destroy(reb_eval_spec *s); /* accepts NULL */

size_t reb_eval_spec_repetitions(const reb_eval_spec *s); /* N */
size_t reb_eval_spec_grid_points(const reb_eval_spec *s); /* P */
size_t reb_eval_spec_examples(const reb_eval_spec *s);    /* 2 N P */
size_t reb_eval_spec_chunk(const reb_eval_spec *s);       /* examples per chunk file */
size_t reb_eval_spec_pipelines(const reb_eval_spec *s);
const char *reb_eval_spec_pipeline_name(const reb_eval_spec *s, size_t k); /* NULL beyond */
/* The reference of pipeline k for the "not worse" check, or -1: the pipeline its "reference" names
 * ("none": -1), else by default, for a kurtogram band, the fixed-band pipeline with the same
 * pre-whitening and order tracking (else the same order tracking without pre-whitening), and for a
 * pre-whitened fixed band the plain fixed band with the same order tracking; a plain fixed band
 * has none. */
int reb_eval_spec_reference(const reb_eval_spec *s, size_t k);
/* The threshold S* = -log10(alpha) of the detection score. */
double reb_eval_spec_threshold(const reb_eval_spec *s);
/* Canonical JSON text of the spec (sorted keys, compact); owned by s. */
const char *reb_eval_spec_canonical(const reb_eval_spec *s);
/* 1 when a base pulse of the spec is the built-in SYNTHETIC one, else 0. */
int reb_eval_spec_synthetic(const reb_eval_spec *s);
/* The dataset spec that generates the examples (owned by s). */
const reb_dataset_spec *reb_eval_spec_dataset(const reb_eval_spec *s);

typedef struct {
    const char *out_dir;      /* created if missing (its parent must exist) */
    size_t threads;           /* worker threads, 1..4096 */
    int resume;               /* 0: the folder must hold no chunk file; 1: keep the finished ones */
    reb_ds_progress_fn progress; /* may be NULL; examples done of this run's total */
    void *progress_user;
    reb_cancel_fn cancel;     /* may be NULL; polled by the calling thread at least every 0.2 s while
                                 it waits and before each chunk file: nonzero stops the run with
                                 REB_ECANCELED (finished chunk files kept: continue with resume) */
    void *cancel_user;
} reb_eval_run_config;

reb_eval_run_config reb_eval_run_config_default(const char *out_dir);

/* Generate and analyse every example not yet in a chunk file of cfg->out_dir, on the dataset
 * engine's runner (workers analyse, the calling thread writes whole chunk files). First the first
 * example of each class is generated and analysed, so that a spec that cannot run writes nothing.
 * The folder is locked for the run (another rebsim run writing into it: REB_EIO "in use").
 * *n_done_before (may be NULL) = examples already present. Returns REB_OK, REB_EINVAL (bad config,
 * the folder holds another spec, chunk files present without resume), REB_EIO, REB_ENOMEM,
 * REB_EINTERNAL, REB_ECANCELED (cfg->cancel), the codes of the generator and of the analysis
 * (message "example i: ..."). */
int reb_eval_run(const reb_eval_spec *s, const reb_eval_run_config *cfg, size_t *n_done_before);

/* ---- the aggregate ---- */

/* Detection at the threshold, for one pipeline at one grid point (or pooled). */
typedef struct {
    size_t n_fault, n_detected;
    double pd, pd_sd, pd_lo, pd_hi;      /* share, its standard error, 95 % Wilson interval */
    size_t n_healthy, n_false;
    double pfa, pfa_sd, pfa_lo, pfa_hi;
    double score_fault_median, score_healthy_median;
} reb_eval_cell;

typedef struct reb_eval_results reb_eval_results;

/* The share p = x / n of n trials, its standard error sqrt(p (1 - p) / n) and 95 % Wilson interval
 * [lo, hi] (NaN for n = 0). */
void reb_eval_share(size_t x, size_t n, double *p, double *sd, double *lo, double *hi);

/* Read every chunk file of out_dir (all must exist: REB_ENODATA names the first missing one) and
 * aggregate. Returns REB_OK, REB_ENODATA, REB_EFORMAT (a chunk file that does not hold this spec's
 * rows), REB_EIO, REB_ENOMEM. */
int reb_eval_results_load(reb_eval_results **out, const reb_eval_spec *s, const char *out_dir);
void reb_eval_results_destroy(reb_eval_results *r); /* accepts NULL */

/* Grid parameters (the spec's grid keys, in the dataset's table order): count, name, value at g. */
size_t reb_eval_results_n_params(const reb_eval_results *r);
const char *reb_eval_results_param_name(const reb_eval_results *r, size_t k);
double reb_eval_results_param(const reb_eval_results *r, size_t g, size_t k);
/* Index of the grid parameter named (e.g. "snr_db"), or -1. */
int reb_eval_results_param_index(const reb_eval_results *r, const char *name);
/* The axis of the checks and figures: snr_db when in the grid, else the first grid parameter;
 * -1 without a grid. */
int reb_eval_results_axis(const reb_eval_results *r);

/* Cell of pipeline k at grid point g; pooled over all grid points when g == (size_t)-1. */
const reb_eval_cell *reb_eval_results_cell(const reb_eval_results *r, size_t g, size_t k);
/* The N scores of pipeline k, class c (0 fault, 1 healthy) at grid point g (borrowed). */
const double *reb_eval_results_scores(const reb_eval_results *r, size_t g, size_t k, int c);

/* ROC of pipeline k at the spec's ROC grid point: n + 1 points (pfa[i], pd[i]) for the thresholds
 * thr[i] (score > thr counts as detected), from (1, 1) at thr[0] = -inf down to (0, 0); the arrays
 * are borrowed. *auc = the area under it (ties counted one half: the Mann-Whitney statistic). */
size_t reb_eval_results_roc(const reb_eval_results *r, size_t k, const double **pfa, const double **pd,
                            const double **thr, double *auc);
size_t reb_eval_results_roc_point(const reb_eval_results *r); /* its grid point */

/* The checks of docs/diagnose.md, for pipeline k along the grid parameter `axis` (the others held).
 * Differences of two detection rates are measured by the two-proportion z statistic
 * z = (p1 - p2) / sqrt(p (1 - p) 2 / N), p the pooled rate (p1 + p2) / 2 (z = 0 when p is 0 or 1):
 * monotone = Pd never falls by more than z = 2 from one value of the axis to the next;
 * worst_vs_ref_sd = the largest z of Pd(ref) - Pd(k) over the grid (NaN when ref is (size_t)-1);
 * "not worse" when it is <= 2. Returns REB_OK, REB_EINVAL (k, axis or ref out of range). */
typedef struct {
    int monotone;             /* 1 when it holds at every step */
    double worst_drop_sd;     /* the largest fall, as z (<= 0: none) */
    double worst_vs_ref_sd;   /* the largest shortfall against ref, as z (NaN: no reference) */
} reb_eval_check;
int reb_eval_results_check(const reb_eval_results *r, size_t k, size_t axis, size_t ref, reb_eval_check *c);

/* Everything above as JSON text (indent 2, a final newline), with the spec and, per pipeline, its
 * reference and checks along reb_eval_results_axis; *out freed with free().
 * Returns REB_OK, REB_ENOMEM. */
int reb_eval_results_json(const reb_eval_results *r, char **out);

#ifdef __cplusplus
}
#endif
#endif
