/* The built-in synthetic base pulse and the decay time of a pulse (Sec. 2.2; docs/pulse.md).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/pulse.h"

#include <assert.h>
#include <complex.h>
#include <math.h>
#include <stdlib.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "core/error_internal.h"
#include "core/parallel.h"

#define PI 3.14159265358979323846

/* One structural mode: free-ringing amplitude (relative), frequency, decay constant. The values
 * only imitate a housing like the paper's (dominant resonances near 1.85 and 6.3 kHz, about half a
 * second to die away); they are not fitted to any measurement. */
typedef struct {
    double f_hz, amplitude, tau_s;
} mode;

/* The six housing modes, then the machine rocking on its mount: a lightly damped low mode (20 Hz,
 * tau 80 ms, i.e. damping ratio 1 / (2 pi f tau) = 0.10, about 0.8 g free-ringing amplitude in the
 * scaled pulse). A hammer hit excites it too, and it is what gives the pulse's spectrum - the FRF
 * of the amplitude law (Sec. 2.4) - its shape over the shaft speeds of the paper's case (11-22 Hz):
 * without it the spectrum there is the flat low-frequency tail of the kHz modes, and the amplitude
 * law would be 1.000 +/- 0.001 over the whole speed range. The mount mode is kept at every rate
 * (it lies far below 0.45 fs); the housing modes give the rate limits. */
static const mode modes[] = {
    {700.0, 0.12, 0.030}, {1850.0, 1.00, 0.068}, {3400.0, 0.25, 0.015},
    {4700.0, 0.15, 0.012}, {6300.0, 1.10, 0.022}, {9800.0, 0.15, 0.008},
    {20.0, 0.04, 0.080},
};
#define N_MODES (sizeof modes / sizeof modes[0])

static const double contact_s = 1.0e-4;  /* half-sine hammer contact: flat force spectrum to ~10 kHz */
static const double peak_g = 50.0;
static const double noise_rms_g = 1.0e-3; /* -94 dB re the peak: "looks measured", below -60 dB */
static const unsigned long noise_seed = 20220704UL; /* fixed: the pulse is part of the library */
static const double adc_codes = 16777216.0;         /* 2^24 */

const char *reb_pulse_builtin_label(void)
{
    return "synthetic built-in stand-in pulse (not a measurement): 6 damped housing modes (1.85 kHz "
           "and 6.3 kHz dominant) and a 20 Hz mount mode excited by a 0.1 ms half-sine, 50 g peak, "
           "1 mg noise, 24-bit ADC of +/-55 g, 0.5 s";
}

size_t reb_pulse_builtin_length(double fs_hz)
{
    /* below REB_PULSE_BUILTIN_MIN_FS_HZ even the lowest housing mode (700 Hz) lies above 0.45 fs:
     * nothing but the mount mode would be left of the pulse */
    if (!isfinite(fs_hz) || fs_hz < REB_PULSE_BUILTIN_MIN_FS_HZ || fs_hz > REB_PULSE_BUILTIN_MAX_FS_HZ) return 0;
    return (size_t)llround(REB_PULSE_BUILTIN_LENGTH_S * fs_hz);
}

/* Response at t >= 0 of the mode impulse response e^{-t/tau} sin(w t) to the force
 * sin(pi tau' / Tc) on [0, Tc]: the convolution integral in closed form,
 * y(t) = Im( e^{s t} int_0^{min(t,Tc)} sin(beta u) e^{-s u} du ), s = -1/tau + j w. */
static double complex contact_integral(double complex s, double beta, double u)
{
    const double complex a = I * beta - s, b = -I * beta - s;
    return ((cexp(a * u) - 1.0) / a - (cexp(b * u) - 1.0) / b) / (2.0 * I);
}

/* The modes of the pulse at a rate: those below 0.45 fs_hz (the others left out rather than
 * aliased), each with its pole s, the norm |int_0^Tc sin(beta u) e^{-s u} du| that makes
 * `amplitude` the free-ringing amplitude whatever the frequency, and that integral itself, the
 * contact factor of every t >= Tc. Computed once per pulse instead of at every sample. */
typedef struct {
    size_t n;
    double amplitude[N_MODES], norm[N_MODES];
    double complex s[N_MODES], full[N_MODES];
} mode_set;

static void mode_set_init(mode_set *ms, double fs_hz)
{
    const double beta = PI / contact_s;
    ms->n = 0;
    for (size_t m = 0; m < N_MODES; m++) {
        if (modes[m].f_hz >= 0.45 * fs_hz) continue;
        const double complex s = -1.0 / modes[m].tau_s + I * (2.0 * PI * modes[m].f_hz);
        ms->s[ms->n] = s;
        ms->amplitude[ms->n] = modes[m].amplitude;
        ms->full[ms->n] = contact_integral(s, beta, contact_s);
        ms->norm[ms->n] = cabs(ms->full[ms->n]);
        ms->n++;
    }
}

/* The noise-free pulse at time t_s >= 0. */
static double clean_pulse(const mode_set *ms, double t_s)
{
    const double beta = PI / contact_s;
    double y = 0.0;
    for (size_t m = 0; m < ms->n; m++) {
        const double complex c = t_s >= contact_s ? ms->full[m] : contact_integral(ms->s[m], beta, t_s);
        const double complex v = cexp(ms->s[m] * t_s) * c;
        y += ms->amplitude[m] * cimag(v) / ms->norm[m];
    }
    return y;
}

static int builtin_fs_error(double fs_hz)
{
    return reb__error(REB_EINVAL,
                      "built-in pulse: fs %g Hz is outside %g .. %g Hz (below, even its lowest housing mode, %g Hz, lies above "
                      "0.45 fs; give a measured pulse file for a lower rate)",
                      fs_hz, REB_PULSE_BUILTIN_MIN_FS_HZ, REB_PULSE_BUILTIN_MAX_FS_HZ, modes[0].f_hz);
}

/* The sampled pulse in blocks of BUILTIN_BLOCK, and the 1 MHz peak search in BUILTIN_BLOCKS parts. */
#define BUILTIN_BLOCK ((size_t)2048)
#define BUILTIN_BLOCKS ((size_t)8)
#define BUILTIN_PEAK_SAMPLES ((size_t)10000) /* the peak search: the first 10 ms at 1 MHz */
typedef struct {
    mode_set ms;
    double fs_hz, *out;
    size_t n;
    double peak[BUILTIN_BLOCKS];
} builtin_job;

static int builtin_block(void *ctx, size_t item, unsigned worker)
{
    (void)worker;
    builtin_job *J = ctx;
    if (item < BUILTIN_BLOCKS) {
        double peak = 0.0;
        for (size_t i = item * BUILTIN_PEAK_SAMPLES / BUILTIN_BLOCKS; i < (item + 1) * BUILTIN_PEAK_SAMPLES / BUILTIN_BLOCKS;
             i++)
            peak = fmax(peak, fabs(clean_pulse(&J->ms, 1e-6 * (double)i)));
        J->peak[item] = peak;
        return REB_OK;
    }
    const size_t i0 = (item - BUILTIN_BLOCKS) * BUILTIN_BLOCK, i1 = i0 + BUILTIN_BLOCK < J->n ? i0 + BUILTIN_BLOCK : J->n;
    for (size_t i = i0; i < i1; i++) J->out[i] = clean_pulse(&J->ms, (double)i / J->fs_hz);
    return REB_OK;
}

int reb_pulse_builtin_fill(double fs_hz, double *out, size_t n)
{
    assert(out);
    size_t want = reb_pulse_builtin_length(fs_hz);
    if (want == 0) return builtin_fs_error(fs_hz);
    if (n != want)
        return reb__error(REB_EINVAL, "built-in pulse: buffer of %zu samples, need %zu at %g Hz", n, want, fs_hz);
    builtin_job J;
    mode_set_init(&J.ms, fs_hz);
    J.fs_hz = fs_hz;
    J.out = out;
    J.n = n;
    /* Scale by the peak of the continuous curve (sampled at 1 MHz over the first 10 ms, where the
     * peak lies), not of the samples, so every rate gets the same curve. Both curves are sums of
     * damped modes sample by sample (some 10 ms of complex exponentials at 25 kHz): computed in
     * blocks on the cores, each sample as on one thread, the peak the largest block peak. */
    const size_t items = BUILTIN_BLOCKS + (n + BUILTIN_BLOCK - 1) / BUILTIN_BLOCK;
    (void)reb__par_for(reb__threads_resolve(0), items, builtin_block, &J);
    double peak = 0.0;
    for (size_t b = 0; b < BUILTIN_BLOCKS; b++) peak = fmax(peak, J.peak[b]);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    if (!r) return reb__error(REB_ENOMEM, "built-in pulse: cannot allocate the noise generator");
    gsl_rng_set(r, noise_seed);
    const double lsb = 2.0 * REB_PULSE_BUILTIN_FULL_SCALE_G / adc_codes;
    for (size_t i = 0; i < n; i++) {
        double v = out[i] * (peak_g / peak) + gsl_ran_gaussian(r, noise_rms_g);
        double code = fmin(fmax(nearbyint(v / lsb), -adc_codes / 2.0), adc_codes / 2.0 - 1.0);
        out[i] = code * lsb;
    }
    gsl_rng_free(r);
    return REB_OK;
}

int reb_pulse_builtin(double fs_hz, double **pulse, size_t *n)
{
    assert(pulse && n);
    *pulse = NULL;
    *n = 0;
    size_t len = reb_pulse_builtin_length(fs_hz);
    if (len == 0) return builtin_fs_error(fs_hz);
    double *x = reb__malloc_array(len, sizeof *x);
    if (!x) return REB_ENOMEM;
    int rc = reb_pulse_builtin_fill(fs_hz, x, len);
    if (rc != REB_OK) {
        free(x);
        return rc;
    }
    *pulse = x;
    *n = len;
    return REB_OK;
}

/* ---------------------------------------------------------------------------------------------- */

reb_decay_config reb_decay_config_default(void)
{
    reb_decay_config c = {0.010, 60.0, 2.0};
    return c;
}

/* Sum of squares of x[j .. j+w), updated incrementally and recomputed exactly every 4096 steps
 * so rounding cannot accumulate from a 50 g peak into a milli-g tail. */
typedef struct {
    const double *x;
    size_t w, j, steps;
    double sum;
} window_sum;

static double exact_sum(const double *x, size_t j, size_t w)
{
    double s = 0.0;
    for (size_t i = j; i < j + w; i++) s += x[i] * x[i];
    return s;
}

static void ws_start(window_sum *ws, const double *x, size_t w, size_t j)
{
    ws->x = x;
    ws->w = w;
    ws->j = j;
    ws->steps = 0;
    ws->sum = exact_sum(x, j, w);
}

/* Move one sample forward (dir = +1) or back (dir = -1). */
static void ws_move(window_sum *ws, int dir)
{
    const double *x = ws->x;
    if (dir > 0) {
        ws->sum += x[ws->j + ws->w] * x[ws->j + ws->w] - x[ws->j] * x[ws->j];
        ws->j++;
    } else {
        ws->j--;
        ws->sum += x[ws->j] * x[ws->j] - x[ws->j + ws->w] * x[ws->j + ws->w];
    }
    if (++ws->steps == 4096) {
        ws->steps = 0;
        ws->sum = exact_sum(x, ws->j, ws->w);
    }
    if (ws->sum < 0.0) ws->sum = 0.0;
}

int reb_pulse_decay_time(const double *x, size_t n, double fs_hz, double noise_rms,
                         const reb_decay_config *cfg, double *decay_s, int *decayed)
{
    assert(x && decay_s);
    reb_decay_config c = cfg ? *cfg : reb_decay_config_default();
    if (!isfinite(fs_hz) || fs_hz <= 0.0) return reb__error(REB_EINVAL, "decay time: fs %g Hz must be > 0", fs_hz);
    if (!isfinite(c.window_s) || c.window_s <= 0.0 || !isfinite(c.drop_db) || c.drop_db <= 0.0 ||
        !isfinite(c.noise_factor) || c.noise_factor < 0.0)
        return reb__error(REB_EINVAL, "decay time: window %g s, drop %g dB, noise factor %g out of range",
                          c.window_s, c.drop_db, c.noise_factor);
    if (!isfinite(noise_rms) || noise_rms < 0.0)
        return reb__error(REB_EINVAL, "decay time: noise level %g must be finite and >= 0", noise_rms);
    size_t w = (size_t)llround(c.window_s * fs_hz);
    if (w < 1) w = 1;
    if (n < w)
        return reb__error(REB_EINVAL, "decay time: %zu samples, shorter than one %g s window", n, c.window_s);
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return reb__error(REB_EINVAL, "decay time: sample %zu is not finite", i);

    window_sum ws;
    ws_start(&ws, x, w, 0);
    double max_sum = ws.sum;
    for (size_t j = 1; j + w <= n; j++) {
        ws_move(&ws, +1);
        max_sum = fmax(max_sum, ws.sum);
    }
    if (max_sum <= 0.0) return reb__error(REB_ENODATA, "decay time: the pulse is all zero");
    const double max_rms = sqrt(max_sum / (double)w);
    const double thr = fmax(max_rms * pow(10.0, -c.drop_db / 20.0), c.noise_factor * noise_rms);
    const double thr_sum = thr * thr * (double)w;
    /* Walk back from the last window to the last one at or above the threshold. */
    size_t j = n - w;
    if (ws.sum >= thr_sum) {
        *decay_s = (double)n / fs_hz;
        if (decayed) *decayed = 0;
        return REB_OK;
    }
    while (j > 0) {
        ws_move(&ws, -1);
        j--;
        if (ws.sum >= thr_sum) break;
    }
    /* j is the last window above; when even the first is below (the noise floor lies above the
     * whole envelope) the pulse is "decayed" from the first window centre on. */
    const double first_below = ws.sum >= thr_sum ? (double)(j + 1) : 0.0;
    *decay_s = (first_below + 0.5 * (double)w) / fs_hz;
    if (decayed) *decayed = 1;
    return REB_OK;
}
