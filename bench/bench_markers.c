/* Benchmark of the marker stage of the pipeline (step 1, src/analysis/pipeline.c) on long records of
 * the paper's speed profile at 25 kHz: the pieces at 1 and 2 threads (pre-generated markers from an
 * array, the serial speed scan (checks, sum, the cycle counts entering each block), the reconstruction at shaft and bearing rate, the comparison with the true
 * speed) and the stage inside reb_pipeline_run (from the start of the run to the progress call
 * "marker sets": the signal check, the marker sets, the first touch of the work buffers; a new
 * pipeline each time, as one `rebsim analyze` process has). Best of 5 wall times; the limit measured
 * in the same run is a memcpy of the bytes the stage reads (marker array, speed, true speed), and
 * the speed-up of 2 threads over 1. Not a test.
 * usage: bench_markers [seconds ...]   (default 60 600)
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "bench_util.h"
#include "rebsim/rebsim.h"

#define FS 25000.0
#define ORDER 4.88
#define REPS 5

typedef struct {
    double t0, t_stage;
    int seen;
} stage_clock;

static void on_progress(void *ctx, double fraction, const char *stage)
{
    (void)fraction;
    stage_clock *c = ctx;
    if (!c->seen && strcmp(stage, "marker sets") == 0) {
        c->t_stage = now_s() - c->t0;
        c->seen = 1;
    }
}

static int stop_after_stage(void *user) { return ((const stage_clock *)user)->seen; }

static void die(const char *what)
{
    fprintf(stderr, "bench_markers: %s: %s\n", what, reb_last_error());
    exit(1);
}

int main(int argc, char **argv)
{
    const char *def[2] = {"60", "600"};
    int nd = argc > 1 ? argc - 1 : 2;
    for (int d = 0; d < nd; d++) {
        const double dur = atof(argc > 1 ? argv[d + 1] : def[d]);
        const size_t n = (size_t)(dur * FS);
        double *v = malloc(n * sizeof *v), *mk = calloc(n, sizeof *mk), *x = malloc(n * sizeof *x);
        double *phi0 = malloc(2 * (reb__nblocks(n) + 1) * sizeof *phi0);
        if (!v || !mk || !x || !phi0) die("out of memory");
        reb_speed_config sc = reb_speed_config_default();
        reb_speed *sp = NULL;
        if (reb_speed_create(&sp, &sc, dur)) die("speed");
        reb_speed_sample(sp, 0.0, FS, v, n);
        reb_speed_destroy(sp);
        /* pre-generated markers: the bearing-rate crossings rounded to the sample; a noise-like signal */
        double *t = NULL, sum = 0.0;
        size_t m = 0;
        const reb_recon_config rc[2] = {reb_recon_config_default(FS, 1.0), reb_recon_config_default(FS, ORDER)};
        const double *phi_b = phi0 + reb__nblocks(n) + 1;
        if (reb__speed_scan(v, n, rc, 2, phi0, &sum) || reb__markers_reconstruct_mt(&rc[1], v, n, phi_b, NULL, 1, &t, &m))
            die("markers");
        for (size_t k = 0; k < m; k++) mk[(size_t)floor(t[k] * FS + 0.5) < n ? (size_t)floor(t[k] * FS + 0.5) : n - 1] = 1.0;
        free(t);
        for (size_t i = 0; i < n; i++) x[i] = sin(0.37 * (double)i) * sin(1e-3 * (double)i);
        printf("%.0f s, %zu samples, %zu bearing-rate markers (best of %d, wall ms)\n", dur, n, m, REPS);
        /* the limit: a memcpy of the bytes the stage reads (marker array, speed, true speed) */
        double *dst = malloc(n * sizeof *dst), mc = 1e30;
        if (!dst) die("out of memory");
        for (int r = 0; r < REPS; r++) {
            double c0 = now_s();
            memcpy(dst, mk, n * sizeof *dst);
            memcpy(dst, v, n * sizeof *dst);
            memcpy(dst, v, n * sizeof *dst);
            mc = fmin(mc, now_s() - c0 + 0.0 * dst[r]);
        }
        free(dst);
        double stage[3] = {0.0, 0.0, 0.0};
        for (unsigned th = 1; th <= 2; th++) {
            double best[6] = {1e30, 1e30, 1e30, 1e30, 1e30, 1e30};
            for (int r = 0; r < REPS; r++) {
                double ts[6];
                double *ta = NULL, *tsh = NULL, *tb = NULL;
                size_t ma = 0, msh = 0, mb = 0;
                reb_marker_compare cmp;
                double c0 = now_s();
                if (reb__markers_from_array_mt(mk, n, FS, th, &ta, &ma)) die("array");
                ts[0] = now_s() - c0;
                c0 = now_s();
                if (reb__speed_scan(v, n, rc, 2, phi0, &sum)) die("scan");
                ts[1] = now_s() - c0;
                c0 = now_s();
                if (reb__markers_reconstruct_mt(&rc[0], v, n, phi0, NULL, th, &tsh, &msh)) die("shaft");
                ts[2] = now_s() - c0;
                c0 = now_s();
                if (reb__markers_reconstruct_mt(&rc[1], v, n, phi_b, NULL, th, &tb, &mb)) die("bearing");
                ts[3] = now_s() - c0;
                c0 = now_s();
                if (reb__markers_compare_mt(ta, ma, ORDER, v, n, FS, NULL, 0, th, &cmp) ||
                    reb__markers_compare_mt(tsh, msh, 1.0, v, n, FS, NULL, 0, th, &cmp) ||
                    reb__markers_compare_mt(tb, mb, ORDER, v, n, FS, NULL, 0, th, &cmp))
                    die("compare");
                ts[4] = now_s() - c0;
                free(ta);
                free(tsh);
                free(tb);
                /* the stage in the pipeline, a new object (its work buffers touched for the first time) */
                reb_pipeline_config cfg = reb_pipeline_config_default(FS);
                cfg.fault.order = ORDER;
                cfg.threads = th;
                stage_clock sclk = {0.0, 0.0, 0};
                cfg.progress = on_progress;
                cfg.progress_ctx = &sclk;
                cfg.cancel = stop_after_stage;
                cfg.cancel_user = &sclk;
                reb_pipeline *p = NULL;
                if (reb_pipeline_create(&p, &cfg)) die("pipeline");
                reb_pipeline_input in;
                reb_pipeline_input_init(&in);
                in.x = x;
                in.n = n;
                in.marker_array = mk;
                in.speed_hz = v;
                in.true_speed_hz = v;
                sclk.t0 = now_s();
                int prc = reb_pipeline_run(p, &in);
                if (prc != REB_ECANCELED || !sclk.seen) die("pipeline run");
                reb_clear_error();
                ts[5] = sclk.t_stage;
                reb_pipeline_destroy(p);
                for (int k = 0; k < 6; k++) best[k] = fmin(best[k], ts[k]);
            }
            printf("  threads %u: array %.1f  speed scan %.1f  shaft %.1f  bearing %.1f  compare x3 %.1f  | "
                   "pipeline stage %.1f\n",
                   th, 1e3 * best[0], 1e3 * best[1], 1e3 * best[2], 1e3 * best[3], 1e3 * best[4], 1e3 * best[5]);
            stage[th] = best[5];
        }
        printf("  stage: %.1fx a memcpy of the %zu MB it reads (%.1f ms) at 2 threads; 2 threads %.2fx faster than 1\n",
               stage[2] / mc, 3 * n * sizeof(double) >> 20, 1e3 * mc, stage[1] / stage[2]);
        free(v);
        free(mk);
        free(x);
        free(phi0);
    }
    return 0;
}
