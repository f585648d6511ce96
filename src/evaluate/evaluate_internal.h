/* Private structures of the evaluation module (include/rebsim/evaluate.h). Not installed.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_EVALUATE_INTERNAL_H
#define REB_EVALUATE_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "rebsim/dataset.h"
#include "rebsim/evaluate.h"

/* One detection pipeline of the spec. */
typedef struct {
    char name[32];       /* a results name: letter, then letters, digits, '_' */
    int band_auto;       /* 1: the kurtogram's band; 0: the fixed band below */
    int criterion;       /* the kurtogram's criterion (reb_kurtogram_criterion) */
    double hp_hz, bp_hi_hz, lp_hz; /* the envelope's band and low-pass (fixed band; lp also with auto) */
    int prewhiten;       /* 1: cepstral pre-whitening first */
    int order_tracking;  /* 1: envelope order spectrum with markers from the true shaft speed */
    unsigned levels;     /* kurtogram levels (0 = the most the record allows, at most 7) */
    char reference[32];  /* "reference" as given ("" = the default rule; "none" = no reference) */
    int ref;             /* the reference pipeline's index, -1 = none (reb_eval_spec_reference) */
} reb__eval_pipeline;

struct reb_eval_spec {
    char *canonical;             /* the spec as given, sorted keys, compact */
    reb_dataset_spec *ds;        /* classes "fault" and "healthy" (severity 0) */
    size_t reps, grid_points, chunk;
    size_t n_pipes;
    reb__eval_pipeline pipes[REB_EVAL_MAX_PIPELINES];
    unsigned harmonics;          /* comb harmonics */
    double tol_rel, alpha, threshold;
    size_t roc_point;            /* grid point of the ROC curves */
    size_t n_grid;               /* grid parameters, in the dataset table's order */
    int grid_param[REB_EVAL_MAX_GRID_PARAMS]; /* REB__P_* indices */
};

/* Per-example results of one pipeline (a chunk row). */
typedef struct {
    double score, slip, band_lo_hz, band_hi_hz, kurtosis;
} reb__eval_stat;

/* A worker's analysis state (one per thread): the example generator, one analysis pipeline per
 * detection pipeline of the spec (remade when an example's rate or length differs), scratch. */
typedef struct reb__eval_worker reb__eval_worker;
int reb__eval_worker_create(reb__eval_worker **out, const reb_eval_spec *s);
void reb__eval_worker_destroy(reb__eval_worker *w); /* accepts NULL */
/* Generate example i and analyse it with every pipeline of s: st[k] for pipeline k, *seed its
 * dataset seed. Independent of the thread and of the examples analysed before. Returns REB_OK or
 * the generator's / the analysis's code (message "example i: ..."). */
int reb__eval_example(reb__eval_worker *w, const reb_eval_spec *s, size_t i, uint64_t *seed, reb__eval_stat *st);

/* Chunk file name "eval-%06zu.csv". */
void reb__eval_chunk_name(char *buf, size_t len, size_t chunk);
/* The value of dataset parameter p (REB__P_*) in resolved parameters. */
double reb__eval_param_value(const reb_ds_params *q, int p);

#endif
