/* Benchmark of the Sec. 3 chain in the library (reb_pipeline, include/rebsim/analysis.h) on 60 s and
 * 10 min of the paper's reference case at 25 kHz, generated in memory: spectrum, mask, envelope
 * with fault lines, three marker sets with the speed comparison, three envelope order spectra;
 * numbers only (no tables emitted). Prints the time of each stage (from the progress callback), the
 * total wall and CPU time, the peak resident memory (each duration in its own child process) and,
 * measured in the same run, the raw FFTW transforms of the lengths the chain planned (its report's
 * transforms: one r2c and one c2r plan per length, FFTW_ESTIMATE, executed as often as the chain
 * transforms it) with the ratio. The whole `rebsim analyze` process is measured by
 * bench_analyze.sh. Not a test. usage: bench_analysis [seconds ...]   (default: 60 600)
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <fftw3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>

#include "bench_util.h"
#include <unistd.h>

#include "core/fftw_lock.h"
#include "rebsim/analysis.h"
#include "rebsim/error.h"
#include "rebsim/pulse.h"
#include "rebsim/synth.h"

typedef struct {
    double t0, last;
} stages;

static void stage(void *ctx, double fraction, const char *name)
{
    stages *s = ctx;
    double t = now_s();
    printf("  %-40s %7.3f s  (%3.0f %%)\n", name, t - s->last, 100.0 * fraction);
    s->last = t;
}

/* Plan (r2c and c2r) and execute raw FFTW transforms of n: the reference cost of one length. */
static void raw_fft(size_t n, int n_r2c, int n_c2r, double *wall, double *cpu)
{
    double *b = fftw_malloc((n + 2) * sizeof *b);
    if (!b) return;
    for (size_t i = 0; i < n + 2; i++) b[i] = sin(0.001 * (double)i);
    double w0 = now_s(), c0 = cpu_s();
    reb__fftw_lock();
    fftw_plan r = fftw_plan_dft_r2c_1d((int)n, b, (fftw_complex *)b, FFTW_ESTIMATE);
    fftw_plan c = fftw_plan_dft_c2r_1d((int)n, (fftw_complex *)b, b, FFTW_ESTIMATE);
    reb__fftw_unlock();
    for (int k = 0; k < n_r2c; k++) fftw_execute(r);
    for (int k = 0; k < n_c2r; k++) fftw_execute(c);
    *wall += now_s() - w0;
    *cpu += cpu_s() - c0;
    reb__fftw_lock();
    fftw_destroy_plan(r);
    fftw_destroy_plan(c);
    reb__fftw_unlock();
    fftw_free(b);
}

static int run(double seconds)
{
    reb_gen_config cfg = reb_gen_config_default();
    cfg.duration_s = seconds;
    const double fs = cfg.fs_hz;
    double *pulse = NULL;
    size_t np = 0;
    reb_synth *s = NULL;
    if (reb_pulse_builtin(fs, &pulse, &np) || reb_synth_create(&s, &cfg, pulse, np)) {
        fprintf(stderr, "bench_analysis: %s\n", reb_last_error());
        return 1;
    }
    const size_t n = reb_synth_length(s), cap = (size_t)(seconds * 200.0) + 16;
    double *x = malloc(n * sizeof *x), *mk = malloc(n * sizeof *mk), *sp = malloc(n * sizeof *sp);
    reb_impact *imp = malloc(cap * sizeof *imp);
    double *imp_t = malloc(cap * sizeof *imp_t);
    size_t n_imp = 0;
    if (!x || !mk || !sp || !imp || !imp_t || reb_synth_run(s, x, mk, sp, imp, cap, &n_imp)) {
        fprintf(stderr, "bench_analysis: generation failed\n");
        return 1;
    }
    for (size_t i = 0; i < n_imp; i++) imp_t[i] = imp[i].t_s;
    free(imp);
    reb_synth_destroy(s);
    printf("%.0f s at %.0f Hz: %zu samples, %zu impacts\n", seconds, fs, n, n_imp);

    reb_pipeline_config pc = reb_pipeline_config_default(fs);
    pc.fault.order = cfg.impacts.order;
    stages st;
    pc.progress = stage;
    pc.progress_ctx = &st;
    reb_pipeline_input in;
    reb_pipeline_input_init(&in);
    in.x = x;
    in.n = n;
    in.marker_array = mk;
    in.speed_hz = in.true_speed_hz = sp;
    in.impact_times_s = imp_t;
    in.n_impacts = n_imp;
    in.pulse = pulse;
    in.n_pulse = np;
    reb_pipeline *p = NULL;
    double w0 = now_s(), c0 = cpu_s();
    st.t0 = st.last = w0;
    if (reb_pipeline_create(&p, &pc) || reb_pipeline_run(p, &in)) {
        fprintf(stderr, "bench_analysis: %s\n", reb_last_error());
        return 1;
    }
    const double wall = now_s() - w0, cpu = cpu_s() - c0, rss = peak_mib();
    const reb_pipeline_report *R = reb_pipeline_report_get(p);
    double rw = 0.0, rc = 0.0;
    printf("  lengths planned:");
    for (size_t i = 0; i < R->n_transforms; i++) {
        const reb_pipeline_transform *t = &R->transforms[i];
        int record = strcmp(t->what, "record") == 0, angle = strncmp(t->what, "angle", 5) == 0;
        printf(" %zu", t->n);
        raw_fft(t->n, record ? 3 : angle ? 2 : 1, record || angle ? 1 : 0, &rw, &rc);
    }
    printf("\n");
    for (size_t k = 0; k < R->n_sets; k++)
        printf("  %-12s %zu markers, %zu angle samples, sharpness %.3f\n", R->sets[k].label, R->sets[k].markers,
               R->sets[k].angle_samples, R->sets[k].fault_orders[0].sharpness);
    printf("  chain %.3f s wall, %.3f s CPU; the raw FFTW transforms of its lengths %.3f s wall, %.3f s CPU:\n"
           "  ratio %.2f wall (%.2f CPU); peak RSS %.0f MiB (%.1f bytes per input sample, the generator's three\n"
           "  arrays of 8 bytes per sample included)\n",
           wall, cpu, rw, rc, wall / rw, cpu / rc, rss, rss * 1048576.0 / (double)n);
    reb_pipeline_destroy(p);
    free(pulse);
    free(x);
    free(mk);
    free(sp);
    free(imp_t);
    return 0;
}

/* Each duration in its own process: its peak RSS is its own. */
static int run_child(double seconds)
{
    fflush(stdout);
    pid_t pid = fork();
    if (pid < 0) return run(seconds);
    if (pid == 0) {
        int r = run(seconds);
        fflush(stdout);
        _exit(r ? 1 : 0);
    }
    int st = 0;
    if (waitpid(pid, &st, 0) < 0) return 1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 1;
}

int main(int argc, char **argv)
{
    double def[2] = {60.0, 600.0};
    int status = 0;
    if (argc > 1) {
        for (int i = 1; i < argc; i++) status |= run_child(atof(argv[i]));
    } else {
        for (int i = 0; i < 2; i++) status |= run_child(def[i]);
    }
    return status;
}
