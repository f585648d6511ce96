/* The hybrid signal generator: base-pulse copies at the impact times, scaled by the FRF amplitude
 * law, plus noise and background (Jablonski 2022, Sec. 2.3-2.4). Streams in bounded memory.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/synth.h"

#include <assert.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <fftw3.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_interp.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "core/error_internal.h"
#include "core/fftw_lock.h"
#include "model/model_internal.h"

/* Ranges of the amplitude chain (reb_gen_config_validate): within them no finite setting overflows. */
#define REB__AMP_SCATTER_MAX 100.0
#define REB__AMP_POWER_MAX 20.0
#define REB__SNR_MIN_DB (-200.0)
#define REB__SNR_MAX_DB 400.0
#define REB__BG_GAIN_MAX 1e9
/* The largest magnitude the signal may reach (a bound computed at create, set_background). */
#define REB__SIGNAL_MAX 1e300
#define REB__TWO_PI 6.283185307179586476925286766559
/* Work buffer used when the caller does not want the signal itself (noise and overlap state must
 * still advance exactly as if it did). */
#define REB__SCRATCH 4096
/* Sine speed fast path: exact sin/cos at every multiple of this absolute sample index, a rotation
 * table inside (values depend only on the absolute index, never on block boundaries). */
#define REB__SINE_CHUNK 256
/* Noise reference power: quadrature step of the model integral (s) and its point count limits. */
#define REB__POWER_STEP_S 0.005
#define REB__POWER_MIN_PTS 1000.0
#define REB__POWER_MAX_PTS 2000000.0
/* Seed offset of the amplitude-scatter generator, so noise and scatter are independent streams. */
#define REB__SCATTER_SEED_XOR UINT64_C(0x9E3779B97F4A7C15)

struct reb_synth {
    reb_gen_config cfg;
    double fs;
    size_t n_total;
    reb_speed *speed;
    reb_impacts *imp;
    double f_mean;
    /* base pulse and its FRF characteristic */
    double *pulse;
    size_t np;
    double *frf, *frf_x;
    size_t nb;
    double df;
    gsl_interp *frf_interp;
    double h_ref;
    /* noise, scatter, background */
    double noise_sd, ref_power;
    double bound; /* |signal| before the background stays below this (check_signal_bound) */
    gsl_rng *noise_rng, *scatter_rng;
    double *bg;
    size_t nbg;
    /* buffers */
    double *ring;    /* overlap mode: ring[j % np] accumulates sample j for j in [pos, pos + np) */
    double *scratch; /* REB__SCRATCH samples */
    /* sine speed fast path */
    int sine;
    double sf0, samp, sw, sph;
    double rot_c[REB__SINE_CHUNK], rot_s[REB__SINE_CHUNK];
    /* stream state */
    size_t pos;
    int have_cur;
    size_t cur_start;
    double cur_amp;
    reb_impact q[2]; /* pending impacts, q[0] starts next; q[1] gives q[0] its period */
    size_t qn;
    size_t n_fetched;
    int fetch_done;
};

reb_gen_config reb_gen_config_default(void)
{
    reb_gen_config c;
    memset(&c, 0, sizeof c);
    c.fs_hz = 25000.0;
    c.duration_s = 1.0;
    c.impacts.order = 4.88;
    c.impacts.jitter = 0.02;
    c.impacts.start_phase = 0.0;
    c.impacts.seed = 1;
    c.speed = reb_speed_config_default();
    c.mode = REB_PULSE_PAPER;
    c.amp = REB_AMP_FRF;
    c.amp_power = 1.0;
    c.load_zone_depth = 0.0;
    c.cage_mod_depth = 0.0;
    c.cage_order = 0.4;
    c.amp_scatter = 0.0;
    c.snr_db = NAN;
    c.background_gain = 1.0;
    c.noise_seed = 1;
    return c;
}

static int check_unit(const char *name, double v)
{
    if (!(v >= 0.0 && v <= 1.0))
        return reb__error(REB_EINVAL, "generator: %s must satisfy 0 <= %s <= 1 (got %g)", name, name, v);
    return REB_OK;
}

/* The fields of a profile config that set its highest speed (for messages). */
static const char *highest_speed_fields(const reb_speed_config *sp)
{
    switch (sp->kind) {
    case REB_SPEED_CONSTANT: return "shaft_hz";
    case REB_SPEED_SINE: return "shaft_hz + fm_amp_hz";
    case REB_SPEED_RAMP: return sp->end_hz > sp->start_hz ? "end_hz" : "start_hz";
    case REB_SPEED_RANDOM: return "random_max_hz";
    case REB_SPEED_TABLE: return "the speed table";
    }
    return "speed";
}

/* Bounded work for huge finite parameters: every impact interval at least two samples (the impact
 * rate order x speed at most fs / 2) and no speed fluctuation above Nyquist. Beyond these a pulse
 * would be cut to one sample or none, the stream would hold more impacts than samples, and the
 * speed output would alias; 1e12 rpm ran for minutes and wrote 71 MB of impacts for 0.1 s. */
static int check_rates(const reb_gen_config *cfg)
{
    const double nyq = 0.5 * cfg->fs_hz;
    const reb_speed_config *sp = &cfg->speed;
    const char *fields = highest_speed_fields(sp);
    const double fmax = reb_speed_config_max_hz(sp), rate = cfg->impacts.order * fmax;
    if (!(rate <= nyq))
        return reb__error(REB_EINVAL,
                          "generator: the impact rate order x highest shaft speed = %g x %g Hz (%s) = %g /s is above "
                          "fs_hz / 2 = %g Hz: every impact interval must span at least two samples",
                          cfg->impacts.order, fmax, fields, rate, nyq);
    if (sp->kind == REB_SPEED_SINE && sp->fm_amp_hz != 0.0 && !(sp->fm_rate_hz <= nyq))
        return reb__error(REB_EINVAL, "generator: fm_rate_hz %g Hz is above fs_hz / 2 = %g Hz (the speed would alias)",
                          sp->fm_rate_hz, nyq);
    if (sp->kind == REB_SPEED_RANDOM && sp->random_max_hz > sp->random_min_hz && !(sp->random_bw_hz <= nyq))
        return reb__error(REB_EINVAL,
                          "generator: random_bw_hz %g Hz is above fs_hz / 2 = %g Hz (the speed would alias)",
                          sp->random_bw_hz, nyq);
    return REB_OK;
}

int reb_gen_config_validate(const reb_gen_config *cfg)
{
    assert(cfg);
    int rc;
    if (!isfinite(cfg->fs_hz) || cfg->fs_hz <= 0.0)
        return reb__error(REB_EINVAL, "generator: fs_hz must be finite and > 0 (got %g)", cfg->fs_hz);
    if (!isfinite(cfg->duration_s) || cfg->duration_s <= 0.0)
        return reb__error(REB_EINVAL, "generator: duration_s must be finite and > 0 (got %g)", cfg->duration_s);
    double n = round(cfg->duration_s * cfg->fs_hz);
    if (n < 1.0)
        return reb__error(REB_EINVAL, "generator: duration_s * fs_hz (%g) rounds to no sample",
                          cfg->duration_s * cfg->fs_hz);
    if (n > 9007199254740992.0 || n > (double)SIZE_MAX / 8.0)
        return reb__error(REB_EINVAL, "generator: duration_s * fs_hz (%g samples) is too large", n);
    if ((rc = reb__impacts_config_check(&cfg->impacts)) != REB_OK) return reb__error_context(rc, "generator: ");
    if ((rc = reb__speed_config_check(&cfg->speed, cfg->duration_s)) != REB_OK)
        return reb__error_context(rc, "generator: ");
    if ((rc = check_rates(cfg)) != REB_OK) return rc;
    if (cfg->mode != REB_PULSE_PAPER && cfg->mode != REB_PULSE_OVERLAP)
        return reb__error(REB_EINVAL, "generator: unknown pulse mode %d", (int)cfg->mode);
    if (cfg->amp != REB_AMP_FRF && cfg->amp != REB_AMP_NONE && cfg->amp != REB_AMP_POWER)
        return reb__error(REB_EINVAL, "generator: unknown amplitude mode %d", (int)cfg->amp);
    if (cfg->amp == REB_AMP_POWER && !(fabs(cfg->amp_power) <= REB__AMP_POWER_MAX))
        return reb__error(REB_EINVAL, "generator: amp_power must lie in [-%g, %g] (got %g)", REB__AMP_POWER_MAX,
                          REB__AMP_POWER_MAX, cfg->amp_power);
    if ((rc = check_unit("load_zone_depth", cfg->load_zone_depth)) != REB_OK) return rc;
    if ((rc = check_unit("cage_mod_depth", cfg->cage_mod_depth)) != REB_OK) return rc;
    if (cfg->cage_mod_depth > 0.0 && !(isfinite(cfg->cage_order) && cfg->cage_order > 0.0))
        return reb__error(REB_EINVAL, "generator: cage_order must be finite and > 0 with cage modulation (got %g)",
                          cfg->cage_order);
    /* ranges of the amplitude chain, so that no finite setting overflows the signal (amp_scatter
     * 1e307 made every sample inf); the same as a dataset spec's where it has one */
    if (!(cfg->amp_scatter >= 0.0 && cfg->amp_scatter <= REB__AMP_SCATTER_MAX))
        return reb__error(REB_EINVAL, "generator: amp_scatter must lie in [0, %g] (got %g)", REB__AMP_SCATTER_MAX,
                          cfg->amp_scatter);
    if (!isnan(cfg->snr_db) && !(cfg->snr_db >= REB__SNR_MIN_DB && cfg->snr_db <= REB__SNR_MAX_DB))
        return reb__error(REB_EINVAL, "generator: snr_db must lie in [%g, %g] dB, or NAN for no noise (got %g)",
                          REB__SNR_MIN_DB, REB__SNR_MAX_DB, cfg->snr_db);
    if (!(fabs(cfg->background_gain) <= REB__BG_GAIN_MAX))
        return reb__error(REB_EINVAL, "generator: background_gain must lie in [-%g, %g] (got %g)", REB__BG_GAIN_MAX,
                          REB__BG_GAIN_MAX, cfg->background_gain);
    return REB_OK;
}

/* ---- amplitude law (Sec. 2.4) */

double reb_synth_amplitude_at(const reb_synth *s, double shaft_hz)
{
    assert(s);
    switch (s->cfg.amp) {
    case REB_AMP_NONE: return 1.0;
    case REB_AMP_POWER: return pow(shaft_hz / s->f_mean, s->cfg.amp_power);
    case REB_AMP_FRF: {
        /* the FRF characteristic is tabulated up to Nyquist; speeds beyond it are held */
        double f = shaft_hz < 0.0 ? 0.0 : shaft_hz, fmax = s->frf_x[s->nb - 1];
        if (f > fmax) f = fmax;
        return gsl_interp_eval(s->frf_interp, s->frf_x, s->frf, f, NULL) / s->h_ref;
    }
    }
    return NAN;
}

/* One-sided amplitude spectrum of the full base pulse: |X_k| 2/n, DC and Nyquist |X_k| / n. */
static int compute_frf(reb_synth *s)
{
    if (s->np > (size_t)INT_MAX)
        return reb__error(REB_EINVAL, "generator: base pulse of %zu samples is too long for the FFT", s->np);
    const size_t n = s->np, nb = n / 2 + 1;
    s->nb = nb;
    s->df = s->fs / (double)n;
    s->frf = reb__malloc_array(nb, sizeof *s->frf);
    s->frf_x = reb__malloc_array(nb, sizeof *s->frf_x);
    double *in = fftw_alloc_real(n);
    fftw_complex *out = fftw_alloc_complex(nb);
    int rc = REB_OK;
    if (!s->frf || !s->frf_x || !in || !out) {
        rc = reb__error(REB_ENOMEM, "generator: out of memory for the FRF of a %zu-sample pulse", n);
        goto done;
    }
    reb__fftw_lock();
    fftw_plan p = fftw_plan_dft_r2c_1d((int)n, in, out, FFTW_ESTIMATE);
    reb__fftw_unlock();
    if (!p) {
        rc = reb__error(REB_EINTERNAL, "generator: FFTW could not plan a %zu-point transform", n);
        goto done;
    }
    memcpy(in, s->pulse, n * sizeof *in);
    fftw_execute(p);
    reb__fftw_lock();
    fftw_destroy_plan(p);
    reb__fftw_unlock();
    for (size_t k = 0; k < nb; k++) {
        double mag = hypot(out[k][0], out[k][1]);
        int edge = k == 0 || (n % 2 == 0 && k == n / 2);
        s->frf[k] = mag * (edge ? 1.0 : 2.0) / (double)n;
        s->frf_x[k] = (double)k * s->df;
    }
done:
    fftw_free(out);
    fftw_free(in);
    return rc;
}

/* ---- noise reference power (documented in synth.h and docs/model.md) */

/* Energy of the first len samples of the pulse, linear in a fractional last sample. */
static double prefix_energy(const double *cum, const double *p, size_t np, double len)
{
    if (!(len < (double)np)) return cum[np];
    size_t m = (size_t)len;
    return cum[m] + (len - (double)m) * p[m] * p[m];
}

static double modulation_mean_square(double depth)
{
    /* factor (1 - d/2) + (d/2) cos(phi), phi uniform */
    return (1.0 - 0.5 * depth) * (1.0 - 0.5 * depth) + depth * depth / 8.0;
}

static double scatter_mean_square(double sc)
{
    if (sc == 0.0) return 1.0;
    /* E[max(0, 1 + sc e)^2] for e ~ N(0,1): Q(c)(1 + sc^2) + sc phi(c), c = -1/sc */
    double c = -1.0 / sc;
    return gsl_cdf_ugaussian_Q(c) * (1.0 + sc * sc) + sc * gsl_ran_ugaussian_pdf(c);
}

static int compute_ref_power(reb_synth *s)
{
    double *cum = reb__malloc_array(s->np + 1, sizeof *cum);
    if (!cum) return REB_ENOMEM;
    cum[0] = 0.0;
    for (size_t i = 0; i < s->np; i++) cum[i + 1] = cum[i] + s->pulse[i] * s->pulse[i];
    const double T = s->cfg.duration_s, order = s->cfg.impacts.order;
    double npts = fmin(REB__POWER_MAX_PTS, fmax(REB__POWER_MIN_PTS, ceil(T / REB__POWER_STEP_S)));
    size_t nq = (size_t)npts;
    double h = T / (double)nq, acc = 0.0;
    for (size_t q = 0; q < nq; q++) {
        double t = ((double)q + 0.5) * h, f = reb_speed_hz(s->speed, t);
        if (!(f > 0.0)) continue;
        double a = reb_synth_amplitude_at(s, f);
        /* paper mode: a pulse lasts one local period fs / (order f); overlap: its whole length */
        double len = s->cfg.mode == REB_PULSE_PAPER ? s->fs / (order * f) : (double)s->np;
        acc += order * f * a * a * prefix_energy(cum, s->pulse, s->np, len);
    }
    free(cum);
    s->ref_power = acc * h / (T * s->fs) * modulation_mean_square(s->cfg.load_zone_depth) *
                   modulation_mean_square(s->cfg.cage_mod_depth) * scatter_mean_square(s->cfg.amp_scatter);
    if (!(s->ref_power > 0.0) || !isfinite(s->ref_power))
        return reb__error(REB_EINVAL, "generator: the clean signal has no power (%g): snr_db is undefined",
                          s->ref_power);
    s->noise_sd = sqrt(s->ref_power / pow(10.0, s->cfg.snr_db / 10.0));
    return REB_OK;
}

/* ---- impacts queue */

static int fetch_impact(reb_synth *s, reb_impact *out)
{
    double t;
    int rc = reb__impacts_next_any(s->imp, &t);
    if (rc != 1) return rc;
    out->index = s->n_fetched++;
    out->t_s = t;
    double x = round(t * s->fs);
    out->start = x >= (double)SIZE_MAX ? SIZE_MAX : (size_t)x;
    out->period_s = NAN;
    const reb__speed_point *pt = reb__impacts_point(s->imp);
    out->shaft_hz = pt->hz;
    double a = reb_synth_amplitude_at(s, out->shaft_hz);
    if (s->cfg.load_zone_depth > 0.0 || s->cfg.cage_mod_depth > 0.0) {
        double th = pt->angle_rev;
        if (s->cfg.load_zone_depth > 0.0)
            a *= 1.0 - s->cfg.load_zone_depth * (1.0 - cos(REB__TWO_PI * (th - floor(th)))) * 0.5;
        if (s->cfg.cage_mod_depth > 0.0) {
            double tc = s->cfg.cage_order * th;
            a *= 1.0 - s->cfg.cage_mod_depth * (1.0 - cos(REB__TWO_PI * (tc - floor(tc)))) * 0.5;
        }
    }
    if (s->cfg.amp_scatter > 0.0) {
        double g = 1.0 + s->cfg.amp_scatter * gsl_ran_gaussian(s->scatter_rng, 1.0);
        a *= g > 0.0 ? g : 0.0;
    }
    out->amplitude = a;
    return 1;
}

static int refill(reb_synth *s)
{
    while (s->qn < 2 && !s->fetch_done) {
        int rc = fetch_impact(s, &s->q[s->qn]);
        if (rc < 0) return rc;
        if (rc == 0) s->fetch_done = 1;
        else s->qn++;
    }
    return REB_OK;
}

/* ---- rendering */

static void render_paper(const reb_synth *s, size_t j, double *y, size_t run)
{
    size_t m = 0;
    if (s->have_cur) {
        size_t o = j - s->cur_start;
        if (o < s->np) {
            m = s->np - o < run ? s->np - o : run;
            const double a = s->cur_amp, *p = s->pulse + o;
            for (size_t i = 0; i < m; i++) y[i] = a * p[i];
        }
    }
    if (m < run) memset(y + m, 0, (run - m) * sizeof *y);
}

static void overlap_add(reb_synth *s, size_t j, double a)
{
    const size_t np = s->np, r0 = j % np, n1 = np - r0;
    double *r = s->ring;
    const double *p = s->pulse;
    for (size_t m = 0; m < n1; m++) r[r0 + m] += a * p[m];
    for (size_t m = n1; m < np; m++) r[m - n1] += a * p[m];
}

static void render_overlap(reb_synth *s, size_t j, double *y, size_t run)
{
    const size_t np = s->np;
    size_t done = 0;
    while (done < run) {
        size_t r0 = (j + done) % np, len = np - r0 < run - done ? np - r0 : run - done;
        memcpy(y + done, s->ring + r0, len * sizeof *y);
        memset(s->ring + r0, 0, len * sizeof *y);
        done += len;
    }
}

/* Produce samples [pos, pos + n) into y (never NULL). Impacts starting at those samples are written
 * to impacts[*n_imp ...] while room remains (cap); when full, drop != 0 counts them in *n_lost and
 * goes on, drop == 0 ends the block early before the sample of the impact that does not fit. */
static int gen_block(reb_synth *s, double *y, double *marker, size_t n, reb_impact *impacts, size_t cap,
                     int drop, size_t *n_out, size_t *n_imp, size_t *n_lost)
{
    const size_t pos0 = s->pos;
    size_t done = 0;
    int rc;
    if (marker) memset(marker, 0, n * sizeof *marker);
    while (done < n) {
        const size_t j = s->pos;
        while (s->qn > 0 && s->q[0].start <= j) {
            reb_impact *im = &s->q[0];
            if (impacts) {
                if (*n_imp < cap) {
                    impacts[*n_imp] = *im;
                    impacts[*n_imp].period_s = s->qn > 1 ? s->q[1].t_s - im->t_s : NAN;
                    (*n_imp)++;
                } else if (drop) {
                    (*n_lost)++;
                } else {
                    goto stop;
                }
            }
            if (marker) marker[done] = 1.0;
            if (s->cfg.mode == REB_PULSE_PAPER) {
                /* Sec. 2.3: this pulse replaces the previous one from its own start sample */
                s->have_cur = 1;
                s->cur_start = j;
                s->cur_amp = im->amplitude;
            } else {
                overlap_add(s, j, im->amplitude);
            }
            s->q[0] = s->q[1];
            s->qn--;
            if ((rc = refill(s)) != REB_OK) return rc;
        }
        size_t next = s->qn > 0 ? s->q[0].start : SIZE_MAX;
        size_t run = n - done;
        if (next - j < run) run = next - j;
        if (s->cfg.mode == REB_PULSE_PAPER) render_paper(s, j, y + done, run);
        else render_overlap(s, j, y + done, run);
        s->pos += run;
        done += run;
    }
stop:
    if (done == 0 && n > 0) return reb__error(REB_ERANGE, "generator: impacts buffer too small for sample %zu", s->pos);
    if (s->noise_sd > 0.0)
        for (size_t i = 0; i < done; i++) y[i] += gsl_ran_gaussian_ziggurat(s->noise_rng, s->noise_sd);
    if (s->bg) {
        const double g = s->cfg.background_gain;
        size_t k = pos0 % s->nbg;
        for (size_t i = 0; i < done; i++) {
            y[i] += g * s->bg[k];
            if (++k == s->nbg) k = 0;
        }
    }
    *n_out = done;
    return REB_OK;
}

static void fill_speed(const reb_synth *s, size_t i0, double *v, size_t n)
{
    if (!s->sine) {
        reb__speed_sample_index(s->speed, i0, s->fs, v, n);
        return;
    }
    size_t i = 0;
    while (i < n) {
        size_t a = i0 + i, b = a - a % REB__SINE_CHUNK, j = a - b;
        size_t len = REB__SINE_CHUNK - j < n - i ? REB__SINE_CHUNK - j : n - i;
        double ph = s->sw * ((double)b / s->fs) + s->sph, s0 = sin(ph), c0 = cos(ph);
        const double f0 = s->sf0, A = s->samp, *rc = s->rot_c + j, *rs = s->rot_s + j;
        double *o = v + i;
        /* sin(ph + m d) = sin(ph) cos(m d) + cos(ph) sin(m d) */
        for (size_t m = 0; m < len; m++) o[m] = f0 + A * (s0 * rc[m] + c0 * rs[m]);
        i += len;
    }
}

static int synth_stream(reb_synth *s, double *signal, double *marker, double *speed_hz, size_t n_max,
                        reb_impact *impacts, size_t cap, int drop, size_t *n_out, size_t *n_imp, size_t *n_lost)
{
    const size_t pos0 = s->pos;
    size_t n = s->n_total - s->pos;
    if (n_max < n) n = n_max;
    size_t done = 0;
    *n_imp = 0;
    *n_lost = 0;
    int rc = REB_OK;
    if (signal) {
        rc = gen_block(s, signal, marker, n, impacts, cap, drop, &done, n_imp, n_lost);
    } else {
        while (done < n) {
            size_t want = n - done < REB__SCRATCH ? n - done : REB__SCRATCH, got = 0;
            rc = gen_block(s, s->scratch, marker ? marker + done : NULL, want, impacts, cap, drop, &got, n_imp,
                           n_lost);
            if (rc != REB_OK) {
                if (done > 0 && rc == REB_ERANGE) rc = REB_OK; /* the block simply ends early */
                break;
            }
            done += got;
            if (got < want) break;
        }
    }
    if (rc != REB_OK) {
        *n_out = 0;
        return rc;
    }
    if (speed_hz) fill_speed(s, pos0, speed_hz, done);
    *n_out = done;
    return REB_OK;
}

int reb_synth_next(reb_synth *s, double *signal, double *marker, double *speed_hz, size_t n_max,
                   reb_impact *impacts, size_t n_impacts_max, size_t *n_out, size_t *n_impacts_out)
{
    assert(s && n_out && n_impacts_out);
    size_t lost;
    *n_impacts_out = 0;
    return synth_stream(s, signal, marker, speed_hz, n_max, impacts, n_impacts_max, 0, n_out, n_impacts_out, &lost);
}

int reb_synth_run(reb_synth *s, double *signal, double *marker, double *speed_hz, reb_impact *impacts,
                  size_t n_impacts_max, size_t *n_impacts_out)
{
    assert(s && n_impacts_out);
    *n_impacts_out = 0;
    if (s->pos != 0) return reb__error(REB_EINVAL, "reb_synth_run needs a generator that has not streamed yet");
    size_t n_out, lost;
    int rc = synth_stream(s, signal, marker, speed_hz, s->n_total, impacts, n_impacts_max, 1, &n_out,
                          n_impacts_out, &lost);
    if (rc != REB_OK) return rc;
    if (lost > 0)
        return reb__error(REB_ERANGE, "generator: %zu impacts did not fit the impacts buffer of %zu", lost,
                          n_impacts_max);
    return REB_OK;
}

/* ---- construction */

/* A bound of |signal| before the background: the pulse's peak x the largest amplitude the law
 * gives over the profile's speed range x (1 + 10 amp_scatter) (the scatter's factor beyond ten
 * standard deviations does not occur) x the pulses that can overlap (overlap mode), plus 20 noise
 * standard deviations. Beyond REB__SIGNAL_MAX the stream could overflow to inf: refused here, once,
 * instead of samples that are not numbers (a pulse FRF of 1e-300 at the mean speed, 1e300 samples). */
static int check_signal_bound(reb_synth *s)
{
    double peak = 0.0, amax = 1.0;
    for (size_t i = 0; i < s->np; i++) peak = fmax(peak, fabs(s->pulse[i]));
    const double fhi = reb_speed_config_max_hz(&s->cfg.speed), flo = reb_speed_config_min_hz(&s->cfg.speed);
    if (s->cfg.amp == REB_AMP_FRF) {
        double hmax = 0.0;
        for (size_t k = 0; k < s->nb; k++) hmax = fmax(hmax, s->frf[k]);
        amax = hmax / s->h_ref;
    } else if (s->cfg.amp == REB_AMP_POWER) {
        /* a stopped shaft makes no impact: the lowest speed that counts is a millionth of the mean */
        const double lo = fmax(flo, 1e-6 * s->f_mean);
        amax = fmax(pow(lo / s->f_mean, s->cfg.amp_power), pow(fhi / s->f_mean, s->cfg.amp_power));
    }
    const double over = s->cfg.mode == REB_PULSE_OVERLAP ? ceil((double)s->np * s->cfg.impacts.order * fhi / s->fs) + 1.0 : 1.0;
    s->bound = peak * amax * (1.0 + 10.0 * s->cfg.amp_scatter) * over + 20.0 * s->noise_sd;
    if (!(s->bound <= REB__SIGNAL_MAX))
        return reb__error(REB_EINVAL,
                          "generator: the signal could reach %g (base pulse peak %g x amplitude up to %g x scatter "
                          "%g x %g overlapping pulses, plus noise): beyond the range of the outputs; scale the pulse "
                          "or these parameters down",
                          s->bound, peak, amax, 1.0 + 10.0 * s->cfg.amp_scatter, over);
    return REB_OK;
}

static int check_pulse(const reb_gen_config *cfg, const double *pulse, size_t n)
{
    if (!pulse || n == 0) return reb__error(REB_EINVAL, "generator: the base pulse is empty");
    if (cfg->amp == REB_AMP_FRF && n < 2)
        return reb__error(REB_EINVAL, "generator: the FRF amplitude law needs a base pulse of >= 2 samples");
    for (size_t i = 0; i < n; i++)
        if (!isfinite(pulse[i]))
            return reb__error(REB_EINVAL, "generator: base pulse sample %zu is not finite (%g)", i, pulse[i]);
    return REB_OK;
}

int reb_synth_create(reb_synth **out, const reb_gen_config *cfg, const double *pulse, size_t n_pulse)
{
    assert(out && cfg);
    *out = NULL;
    int rc = reb_gen_config_validate(cfg);
    if (rc != REB_OK) return rc;
    if ((rc = check_pulse(cfg, pulse, n_pulse)) != REB_OK) return rc;
    reb_synth *s = calloc(1, sizeof *s);
    if (!s) return reb__error(REB_ENOMEM, "generator: out of memory");
    s->cfg = *cfg;
    s->cfg.speed.table_t_s = NULL; /* borrowed rows are copied by the speed object */
    s->cfg.speed.table_hz = NULL;
    s->fs = cfg->fs_hz;
    s->n_total = (size_t)round(cfg->duration_s * cfg->fs_hz);
    s->np = n_pulse;
    rc = REB_ENOMEM;
    if (!(s->pulse = reb__malloc_array(n_pulse, sizeof *s->pulse))) goto fail;
    memcpy(s->pulse, pulse, n_pulse * sizeof *s->pulse);
    if (!(s->scratch = reb__malloc_array(REB__SCRATCH, sizeof *s->scratch))) goto fail;
    if (cfg->mode == REB_PULSE_OVERLAP && !(s->ring = reb__calloc_array(n_pulse, sizeof *s->ring))) goto fail;
    if ((rc = reb_speed_create(&s->speed, &cfg->speed, cfg->duration_s)) != REB_OK) goto fail;
    if ((rc = reb_impacts_create(&s->imp, &cfg->impacts, s->speed)) != REB_OK) goto fail;
    s->f_mean = reb_speed_mean_hz(s->speed);
    if ((rc = compute_frf(s)) != REB_OK) goto fail;
    if (cfg->amp == REB_AMP_POWER && !(s->f_mean > 0.0)) {
        rc = reb__error(REB_EINVAL, "generator: the power amplitude law needs a mean speed > 0 (got %g Hz)", s->f_mean);
        goto fail;
    }
    if (cfg->amp == REB_AMP_FRF) {
        rc = REB_ENOMEM;
        if (!(s->frf_interp = gsl_interp_alloc(gsl_interp_linear, s->nb))) goto fail;
        rc = REB_EINTERNAL;
        if (gsl_interp_init(s->frf_interp, s->frf_x, s->frf, s->nb) != 0) goto fail;
        s->h_ref = 1.0; /* so that amplitude_at returns H itself */
        s->h_ref = reb_synth_amplitude_at(s, s->f_mean);
        if (!(s->h_ref > 0.0)) {
            rc = reb__error(REB_EINVAL, "generator: the base pulse FRF is zero at the mean speed %g Hz", s->f_mean);
            goto fail;
        }
    }
    rc = REB_ENOMEM;
    if (!(s->noise_rng = gsl_rng_alloc(gsl_rng_mt19937))) goto fail;
    if (!(s->scatter_rng = gsl_rng_alloc(gsl_rng_mt19937))) goto fail;
    gsl_rng_set(s->noise_rng, (unsigned long)cfg->noise_seed);
    gsl_rng_set(s->scatter_rng, (unsigned long)(cfg->noise_seed ^ REB__SCATTER_SEED_XOR));
    if (!isnan(cfg->snr_db) && (rc = compute_ref_power(s)) != REB_OK) goto fail;
    if ((rc = check_signal_bound(s)) != REB_OK) goto fail;
    if (cfg->speed.kind == REB_SPEED_SINE) {
        s->sine = 1;
        s->sf0 = cfg->speed.shaft_hz;
        s->samp = cfg->speed.fm_amp_hz;
        s->sw = REB__TWO_PI * cfg->speed.fm_rate_hz;
        s->sph = cfg->speed.fm_phase_rad;
        for (size_t m = 0; m < REB__SINE_CHUNK; m++) {
            double d = s->sw * ((double)m / s->fs);
            s->rot_c[m] = cos(d);
            s->rot_s[m] = sin(d);
        }
    }
    if ((rc = refill(s)) != REB_OK) goto fail;
    *out = s;
    return REB_OK;
fail:
    reb_synth_destroy(s);
    return rc;
}

void reb_synth_destroy(reb_synth *s)
{
    if (!s) return;
    free(s->bg);
    if (s->scatter_rng) gsl_rng_free(s->scatter_rng);
    if (s->noise_rng) gsl_rng_free(s->noise_rng);
    if (s->frf_interp) gsl_interp_free(s->frf_interp);
    free(s->frf_x);
    free(s->frf);
    reb_impacts_destroy(s->imp);
    reb_speed_destroy(s->speed);
    free(s->ring);
    free(s->scratch);
    free(s->pulse);
    free(s);
}

size_t reb_synth_length(const reb_synth *s)
{
    assert(s);
    return s->n_total;
}

int reb_synth_set_background(reb_synth *s, const double *bg, size_t n)
{
    assert(s);
    if (s->pos != 0) return reb__error(REB_EINVAL, "generator: set the background before the first block");
    if (!bg || n == 0) return reb__error(REB_EINVAL, "generator: the background is empty");
    double bg_peak = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(bg[i]))
            return reb__error(REB_EINVAL, "generator: background sample %zu is not finite (%g)", i, bg[i]);
        bg_peak = fmax(bg_peak, fabs(bg[i]));
    }
    if (!(s->bound + fabs(s->cfg.background_gain) * bg_peak <= REB__SIGNAL_MAX))
        return reb__error(REB_EINVAL, "generator: background_gain %g x the background's peak %g would overflow the signal",
                          s->cfg.background_gain, bg_peak);
    double *c = reb__malloc_array(n, sizeof *c);
    if (!c) return REB_ENOMEM;
    memcpy(c, bg, n * sizeof *c);
    free(s->bg);
    s->bg = c;
    s->nbg = n;
    return REB_OK;
}

const double *reb_synth_frf(const reb_synth *s, size_t *n_bins, double *df_hz)
{
    assert(s);
    if (n_bins) *n_bins = s->nb;
    if (df_hz) *df_hz = s->df;
    return s->frf;
}

const reb_speed *reb_synth_speed(const reb_synth *s)
{
    assert(s);
    return s->speed;
}

double reb_synth_noise_power(const reb_synth *s)
{
    assert(s);
    return s->noise_sd * s->noise_sd;
}

double reb_synth_reference_power(const reb_synth *s)
{
    assert(s);
    return s->ref_power;
}
