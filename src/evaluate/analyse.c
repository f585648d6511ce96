/* Evaluation: one example generated and analysed by every detection pipeline, through the
 * library's analysis pipeline (analysis.h): the fault comb's score in the envelope spectrum, or in
 * the envelope order spectrum of the markers reconstructed from the true shaft speed.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "core/error_internal.h"
#include "dataset/dataset_internal.h"
#include "dataset/generate_internal.h"
#include "evaluate/evaluate_internal.h"
#include "rebsim/analysis.h"
#include "rebsim/error.h"
#include "rebsim/speed.h"

struct reb__eval_worker {
    reb_ds_generator *gen;
    reb_pipeline *pipe[REB_EVAL_MAX_PIPELINES];
    double pipe_fs[REB_EVAL_MAX_PIPELINES];
    double *speed;         /* the true shaft speed of the example, Hz */
    size_t speed_cap;
};

int reb__eval_worker_create(reb__eval_worker **out, const reb_eval_spec *s)
{
    *out = NULL;
    reb__eval_worker *w = calloc(1, sizeof *w);
    if (!w) return reb__error(REB_ENOMEM, "out of memory");
    int rc = reb_ds_generator_create(&w->gen, s->ds);
    if (rc) {
        free(w);
        return rc;
    }
    *out = w;
    return REB_OK;
}

void reb__eval_worker_destroy(reb__eval_worker *w)
{
    if (!w) return;
    reb_ds_generator_destroy(w->gen);
    for (size_t k = 0; k < REB_EVAL_MAX_PIPELINES; k++) reb_pipeline_destroy(w->pipe[k]);
    free(w->speed);
    free(w);
}

/* The analysis pipeline of detection pipeline k for examples at fs_hz (made again when the rate
 * changes: a grid over fs_hz). One thread per pipeline: the workers are the parallelism. */
static int pipeline_for(reb__eval_worker *w, const reb_eval_spec *s, size_t k, double fs_hz, double order,
                        reb_pipeline **out)
{
    if (w->pipe[k] && w->pipe_fs[k] == fs_hz) {
        *out = w->pipe[k];
        return REB_OK;
    }
    reb_pipeline_destroy(w->pipe[k]);
    w->pipe[k] = NULL;
    const reb__eval_pipeline *pp = &s->pipes[k];
    reb_pipeline_config c = reb_pipeline_config_default(fs_hz);
    c.threads = 1;
    c.arrays = 0;
    c.envelope.hp_hz = pp->hp_hz;
    c.envelope.bp_hi_hz = pp->bp_hi_hz;
    c.envelope.lp_hz = pp->lp_hz;
    c.band.select = pp->band_auto ? REB_PIPELINE_BAND_KURTOGRAM : REB_PIPELINE_BAND_FIXED;
    c.band.criterion = pp->criterion;
    c.band.levels = pp->levels;
    c.prewhiten = pp->prewhiten;
    c.order.track = pp->order_tracking;
    c.fault.order = order;
    c.diagnose.enable = 1;
    c.diagnose.cfg.harmonics = s->harmonics;
    c.diagnose.cfg.tol_rel = s->tol_rel;
    c.diagnose.cfg.alpha = s->alpha;
    int rc = reb_pipeline_create(&w->pipe[k], &c);
    if (rc) return reb__error_context(rc, "pipelines[%zu] (%s): ", k, pp->name);
    w->pipe_fs[k] = fs_hz;
    *out = w->pipe[k];
    return REB_OK;
}

int reb__eval_example(reb__eval_worker *w, const reb_eval_spec *s, size_t i, uint64_t *seed, reb__eval_stat *st)
{
    reb_ds_example ex;
    int rc = reb_ds_generate(w->gen, i, &ex);
    if (rc) return rc;
    *seed = ex.p.seed;
    /* the true shaft speed on the example's grid, from its own profile (the generator's) */
    const size_t n = ex.n_samples;
    if (n > w->speed_cap) {
        double *v = reb__realloc_array(w->speed, n, sizeof *v);
        if (!v) {
            reb_ds_example_free(&ex);
            return REB_ENOMEM;
        }
        w->speed = v;
        w->speed_cap = n;
    }
    reb_gen_config g;
    reb__ds_gen_config(&ex.p, &g);
    reb_speed *sp = NULL;
    rc = reb_speed_create(&sp, &g.speed, ex.p.duration_s);
    if (!rc) reb_speed_sample(sp, 0.0, ex.p.fs_hz, w->speed, n);
    reb_speed_destroy(sp);
    for (size_t k = 0; !rc && k < s->n_pipes; k++) {
        reb_pipeline *p = NULL;
        if ((rc = pipeline_for(w, s, k, ex.p.fs_hz, ex.p.order, &p))) break;
        reb_pipeline_input in;
        reb_pipeline_input_init(&in);
        in.x_f32 = ex.samples;
        in.n = n;
        in.speed_hz = w->speed;
        if ((rc = reb_pipeline_run(p, &in))) break;
        const reb_pipeline_report *R = reb_pipeline_report_get(p);
        const reb_pipeline_diagnosis *dg = NULL;
        if (s->pipes[k].order_tracking) {
            for (size_t q = 0; q < R->n_sets; q++)
                if (R->sets[q].kind == REB_SET_SHAFT) dg = R->sets[q].diagnosis;
        } else {
            dg = &R->diagnosis;
        }
        const reb_diag_comb_result *fc = dg && dg->has_fault_comb ? &dg->fault : NULL;
        if (!fc) {
            rc = reb__error(REB_EINTERNAL, "pipelines[%zu] (%s): no fault comb score", k, s->pipes[k].name);
            break;
        }
        st[k].score = fc->score;
        st[k].slip = fc->slip;
        st[k].band_lo_hz = R->envelope.hp_hz;
        st[k].band_hi_hz = R->envelope.bp_hi_hz > 0.0 ? R->envelope.bp_hi_hz : 0.5 * ex.p.fs_hz;
        st[k].kurtosis = R->band.kurtogram ? R->band.chosen.kurtosis : NAN;
    }
    reb_ds_example_free(&ex);
    if (rc) return reb__error_context(rc, "example %zu: ", i);
    return REB_OK;
}
