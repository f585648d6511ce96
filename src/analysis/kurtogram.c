/* Band selection: the fast kurtogram (Antoni 2007) and the STFT spectral kurtosis (Antoni 2006).
 * Definitions, filters and conventions: include/rebsim/kurtogram.h.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/kurtogram.h"

#include <assert.h>
#include <fftw3.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/error_internal.h"
#include "core/fftw_lock.h"
#include "rebsim/spectrum.h"

#define NB 17   /* taps of the two-band filters h0, h1 */
#define NT 25   /* taps of the three-band filters t_0..t_2 */
#define SKIP 16 /* start-up samples of each node left out of its kurtosis */
#define POWER_FLOOR 1e-30

/* A complex sequence as two arrays. */
typedef struct {
    double *re, *im;
} cbuf;

struct reb_kurtogram {
    reb_kurtogram_config cfg;
    size_t rows;
    size_t *row_off;     /* [rows + 1] start of each row in k_map */
    size_t *row_nb;      /* [rows] bands per row */
    double *row_level;   /* [rows] */
    double *k_map;       /* all rows' kurtosis values */
    double *cell[6];     /* the table's other columns per band: level, row, band, lo, hi, fc */
    double hr[NB], hi[NB];         /* h0 (h1 follows from it, see split2) */
    double tr[NT], ti[NT];         /* t_0 (t_1, t_2 follow from it, see split3) */
    double *xc;          /* [n] record minus its mean */
    cbuf depth[REB_KURTOGRAM_MAX_LEVELS + 1][2]; /* the two children made at each depth >= 1 */
    cbuf tern[3];        /* [n / 3] the three-band children of one node */
    reb__rfft *ft;       /* the record's real transform (rfft_internal.h) */
    double *hil;         /* [reb__rfft_buflen(n)]: the record, its spectrum, its Hilbert transform */
    double power_floor;  /* POWER_FLOOR x the record's mean square, for the current execute */
    /* envelope-spectrum criterion: one r2c plan per row (its bands' length less SKIP) */
    size_t *row_len;     /* [rows] samples of a band of the row */
    fftw_plan *es_plan;  /* [rows], NULL for the kurtosis criterion */
    double *es_in;       /* [longest] squared envelope */
    fftw_complex *es_out;
};

struct reb_sk {
    reb_sk_config cfg;
    double *w;           /* [window] Hann */
    double *frame;       /* [window] fftw_malloc'ed */
    fftw_complex *out;   /* [window/2 + 1] */
    double *m2, *m4;     /* [window/2 + 1] accumulators */
    fftw_plan plan;
};

/* ---- filter design (kurtogram.h) ---- */

/* Linear-phase low-pass of `taps` (odd) coefficients: Hamming-windowed sinc of cut-off fc cycles
 * per sample (the -6 dB point), scaled to unit DC gain (MATLAB fir1, scipy firwin). */
static void lowpass_proto(double *p, size_t taps, double fc)
{
    const double mid = 0.5 * (double)(taps - 1);
    double sum = 0.0;
    for (size_t i = 0; i < taps; i++) {
        double t = (double)i - mid;
        double sinc = (t == 0.0) ? 2.0 * fc : sin(2.0 * REB__PI * fc * t) / (REB__PI * t);
        double w = 0.54 - 0.46 * cos(2.0 * REB__PI * (double)i / (double)(taps - 1));
        p[i] = sinc * w;
        sum += p[i];
    }
    for (size_t i = 0; i < taps; i++) p[i] /= sum;
}

/* h[i] = p[i] exp(j 2 pi nu i): the prototype moved to the band centred at nu cycles per sample. */
static void modulate(const double *p, size_t taps, double nu, double *hr, double *hi)
{
    for (size_t i = 0; i < taps; i++) {
        double ph = 2.0 * REB__PI * nu * (double)i;
        hr[i] = p[i] * cos(ph);
        hi[i] = p[i] * sin(ph);
    }
}

static void design_filters(reb_kurtogram *k)
{
    double p[NB], q[NT];
    lowpass_proto(p, NB, 0.2);
    lowpass_proto(q, NT, 0.4 / 3.0);
    modulate(p, NB, 1.0 / 8.0, k->hr, k->hi);
    modulate(q, NT, 1.0 / 12.0, k->tr, k->ti);
}

/* ---- filter and decimate: y[m] = sum_i h[i] s[D m + D - 1 - i], s[< 0] = 0 ----
 * The children of one split share their input samples and their prototype, so all of them are made
 * in one pass: h1[i] = h0[i] j^i, hence with A_r = sum over i = r (mod 4) of h0[i] s[c - i],
 *    y_lo = A0 + A1 + A2 + A3,   y_hi = A0 + j A1 - A2 - j A3;
 * and t_k[i] = t_0[i] w^(k i), w = exp(j pi / 3), hence with B_r over i = r (mod 6),
 *    y_k = sum_r w^(k r) B_r.
 * A split then costs one complex multiply-add per tap and output sample instead of one per child. */

/* The partial sums A_r (mod 4) of one output at c over taps [0, top); top == NB in the steady
 * state, where the constant bound lets the compiler unroll the taps and keep the sums in registers. */
static inline void sums4(cbuf s, size_t c, size_t top, const double *hr, const double *hi, double *ar,
                         double *ai)
{
    for (size_t i = 0; i < top; i++) {
        const double sr = s.re[c - i], si = s.im[c - i];
        ar[i & 3] += hr[i] * sr - hi[i] * si;
        ai[i & 3] += hr[i] * si + hi[i] * sr;
    }
}

static inline void sums6(cbuf s, size_t c, size_t top, const double *hr, const double *hi, double *br,
                         double *bi)
{
    for (size_t i = 0; i < top; i++) {
        const double sr = s.re[c - i], si = s.im[c - i];
        br[i % 6] += hr[i] * sr - hi[i] * si;
        bi[i % 6] += hr[i] * si + hi[i] * sr;
    }
}

static size_t split2(cbuf s, size_t n, const double *hr, const double *hi, cbuf lo, cbuf up)
{
    const size_t m_out = n / 2;
    for (size_t m = 0; m < m_out; m++) {
        const size_t c = 2 * m + 1;
        double ar[4] = {0, 0, 0, 0}, ai[4] = {0, 0, 0, 0};
        if (c + 1 >= NB) sums4(s, c, NB, hr, hi, ar, ai);
        else sums4(s, c, c + 1, hr, hi, ar, ai);
        lo.re[m] = (ar[0] + ar[1]) + (ar[2] + ar[3]);
        lo.im[m] = (ai[0] + ai[1]) + (ai[2] + ai[3]);
        /* (-1)^m brings the upper half-band, folded to negative frequencies, back to [0, 1/2) */
        const double sg = (m & 1) ? -1.0 : 1.0;
        up.re[m] = sg * ((ar[0] - ar[2]) - (ai[1] - ai[3]));
        up.im[m] = sg * ((ai[0] - ai[2]) + (ar[1] - ar[3]));
    }
    return m_out;
}

static size_t split3(cbuf s, size_t n, const double *hr, const double *hi, cbuf *y)
{
    /* w^e = exp(j pi e / 3), e = 0..5 */
    static const double wr[6] = {1.0, 0.5, -0.5, -1.0, -0.5, 0.5};
    static const double wi[6] = {0.0, 0.86602540378443864676, 0.86602540378443864676, 0.0,
                                 -0.86602540378443864676, -0.86602540378443864676};
    const size_t m_out = n / 3;
    for (size_t m = 0; m < m_out; m++) {
        const size_t c = 3 * m + 2;
        double br[6] = {0, 0, 0, 0, 0, 0}, bi[6] = {0, 0, 0, 0, 0, 0};
        if (c + 1 >= NT) sums6(s, c, NT, hr, hi, br, bi);
        else sums6(s, c, c + 1, hr, hi, br, bi);
        for (size_t k = 0; k < 3; k++) {
            double yr = 0.0, yi = 0.0;
            for (size_t r = 0; r < 6; r++) {
                const size_t e = (k * r) % 6;
                yr += wr[e] * br[r] - wi[e] * bi[r];
                yi += wr[e] * bi[r] + wi[e] * br[r];
            }
            y[k].re[m] = yr;
            y[k].im[m] = yi;
        }
    }
    return m_out;
}

/* Paper Eq. 5: K = <|c - <c>|^4> / <|c - <c>|^2>^2 - 2 over c[skip..n-1]. */
static double kurt_cplx(const double *re, const double *im, size_t n, size_t skip, double floor_pow)
{
    if (n <= skip + 1) return 0.0;
    const double *r = re + skip, *q = im + skip;
    const size_t m = n - skip;
    double mr = 0.0, mi = 0.0;
    for (size_t i = 0; i < m; i++) {
        mr += r[i];
        mi += q[i];
    }
    mr /= (double)m;
    mi /= (double)m;
    double s2 = 0.0, s4 = 0.0;
    for (size_t i = 0; i < m; i++) {
        double a = r[i] - mr, b = q[i] - mi, p = a * a + b * b;
        s2 += p;
        s4 += p * p;
    }
    s2 /= (double)m;
    s4 /= (double)m;
    if (!(s2 > floor_pow)) return 0.0;
    return s4 / (s2 * s2) - 2.0;
}

/* The envelope-spectrum criterion (kurtogram.h): the squared envelope e = |c|^2 - <|c|^2> over
 * c[skip..n-1], its bin powers p_k = |DFT(e)_k|^2 for k = 1 .. K (K: the bins up to es_max_hz, at
 * most (n - skip) / 2, in whole blocks of ES_BLOCK), each divided by the mean of its block,
 * q_k = p_k / <p>_block, and K_es = (B + 1) / B <q^2> - 2. The block means take out the envelope
 * spectrum's slow shape (for band-limited noise it falls linearly to 0 at the band width, which
 * alone would read 2/3); for exponential p (noise) E<q^2> = 2 B / (B + 1) exactly (the block's q are
 * B times a flat Dirichlet), so K_es is 0 for noise on average and large when a few lines hold the
 * envelope's energy. */
#define ES_BLOCK 32

static double kurt_envspec(reb_kurtogram *k, size_t row, const double *re, const double *im, size_t n)
{
    const size_t m = n - SKIP;
    double mean = 0.0;
    for (size_t i = 0; i < m; i++) {
        const double a = re[SKIP + i], b = im[SKIP + i];
        k->es_in[i] = a * a + b * b;
        mean += k->es_in[i];
    }
    mean /= (double)m;
    if (!(mean > k->power_floor)) return 0.0;
    for (size_t i = 0; i < m; i++) k->es_in[i] -= mean;
    fftw_execute_dft_r2c(k->es_plan[row], k->es_in, k->es_out);
    /* bins up to es_max_hz: the bin spacing is the record's, fs / n_record, at every level */
    size_t kmax = m / 2;
    if (k->cfg.es_max_hz > 0.0) {
        const double lim = floor(k->cfg.es_max_hz * (double)k->cfg.n / k->cfg.fs_hz);
        if (lim < (double)kmax) kmax = (size_t)lim;
    }
    const size_t blocks = kmax / ES_BLOCK;
    if (blocks == 0) return 0.0;
    double sq = 0.0;
    for (size_t b = 0; b < blocks; b++) {
        double p[ES_BLOCK], pm = 0.0;
        for (size_t i = 0; i < ES_BLOCK; i++) {
            const double *z = k->es_out[1 + b * ES_BLOCK + i];
            p[i] = z[0] * z[0] + z[1] * z[1];
            pm += p[i];
        }
        pm /= ES_BLOCK;
        if (!(pm > 0.0)) continue;
        for (size_t i = 0; i < ES_BLOCK; i++) sq += (p[i] / pm) * (p[i] / pm);
    }
    sq /= (double)(blocks * ES_BLOCK);
    return (ES_BLOCK + 1.0) / ES_BLOCK * sq - 2.0;
}

/* The configured criterion of a band of `row` whose complex envelope is (re, im)[n]. */
static double band_value(reb_kurtogram *k, size_t row, const double *re, const double *im, size_t n)
{
    if (n <= SKIP + 8) return 0.0;
    if (k->cfg.criterion == REB_KURTOGRAM_ENVELOPE_SPECTRUM) return kurt_envspec(k, row, re, im, n);
    return kurt_cplx(re, im, n, SKIP, k->power_floor);
}

/* ---- configuration and object ---- */

reb_kurtogram_config reb_kurtogram_config_default(size_t n, double fs_hz)
{
    reb_kurtogram_config c;
    memset(&c, 0, sizeof c);
    c.n = n;
    c.fs_hz = fs_hz;
    c.levels = 7;
    return c;
}

unsigned reb_kurtogram_max_levels(size_t n)
{
    unsigned l2 = 0;
    while (l2 < 63 && ((size_t)1 << (l2 + 1)) <= n) l2++;
    if (l2 < 8) return 0;
    unsigned m = l2 - 7;
    return m > REB_KURTOGRAM_MAX_LEVELS ? REB_KURTOGRAM_MAX_LEVELS : m;
}

/* Row layout (kurtogram.h): row 0 = level 0; row 2k - 1 = dyadic level k (2^k bands); row 2k =
 * the three-band split of the depth k - 1 nodes (3 2^(k-1) bands, level k - 1 + log2 3). */
static size_t row_dyadic(unsigned depth) { return depth == 0 ? 0 : 2u * depth - 1u; }
static size_t row_ternary(unsigned depth) { return 2u * depth + 2u; }

int reb_kurtogram_create(reb_kurtogram **out, const reb_kurtogram_config *cfg)
{
    assert(out && cfg);
    *out = NULL;
    const reb_kurtogram_config *c = cfg;
    if (!isfinite(c->fs_hz) || c->fs_hz <= 0.0)
        return reb__error(REB_EINVAL, "kurtogram: sample rate %g Hz must be finite and > 0", c->fs_hz);
    if (c->levels < 1 || c->levels > REB_KURTOGRAM_MAX_LEVELS)
        return reb__error(REB_EINVAL, "kurtogram: levels %u is outside 1..%u", c->levels,
                          REB_KURTOGRAM_MAX_LEVELS);
    if (c->n > (size_t)INT_MAX)
        return reb__error(REB_EINVAL, "kurtogram: record of %zu samples exceeds %d", c->n, INT_MAX);
    if (c->n < ((size_t)1 << (c->levels + 7)))
        return reb__error(REB_EINVAL, "kurtogram: %u levels need at least 2^%u = %zu samples (the record "
                          "has %zu: at most %u levels)", c->levels, c->levels + 7,
                          (size_t)1 << (c->levels + 7), c->n, reb_kurtogram_max_levels(c->n));
    if (!isfinite(c->min_bw_hz) || c->min_bw_hz < 0.0 || !isfinite(c->f_lo_hz) || c->f_lo_hz < 0.0 ||
        !isfinite(c->f_hi_hz) || c->f_hi_hz < 0.0)
        return reb__error(REB_EINVAL, "kurtogram: selection limits must be finite and >= 0 (min_bw %g, "
                          "f_lo %g, f_hi %g Hz)", c->min_bw_hz, c->f_lo_hz, c->f_hi_hz);
    if (c->criterion != REB_KURTOGRAM_KURTOSIS && c->criterion != REB_KURTOGRAM_ENVELOPE_SPECTRUM)
        return reb__error(REB_EINVAL, "kurtogram: unknown criterion %d", (int)c->criterion);
    if (!isfinite(c->es_max_hz) || c->es_max_hz < 0.0)
        return reb__error(REB_EINVAL, "kurtogram: es_max_hz %g must be finite and >= 0 (0 = all)", c->es_max_hz);
    if (c->f_hi_hz > 0.0 && c->f_hi_hz <= c->f_lo_hz)
        return reb__error(REB_EINVAL, "kurtogram: f_hi %g Hz must exceed f_lo %g Hz", c->f_hi_hz,
                          c->f_lo_hz);

    reb_kurtogram *k = calloc(1, sizeof *k);
    if (!k) return reb__error(REB_ENOMEM, "out of memory (kurtogram)");
    k->cfg = *c;
    const unsigned L = c->levels;
    const size_t n = c->n;
    k->rows = 2u * L;
    int rc = REB_ENOMEM;
    k->row_off = reb__malloc_array(k->rows + 1, sizeof *k->row_off);
    k->row_nb = reb__malloc_array(k->rows, sizeof *k->row_nb);
    k->row_level = reb__malloc_array(k->rows, sizeof *k->row_level);
    if (!k->row_off || !k->row_nb || !k->row_level) goto fail;
    const double log2_3 = log2(3.0);
    for (unsigned d = 0; d <= L; d++) {
        k->row_nb[row_dyadic(d)] = (size_t)1 << d;
        k->row_level[row_dyadic(d)] = (double)d;
        if (d + 2 <= L) {
            k->row_nb[row_ternary(d)] = (size_t)3 << d;
            k->row_level[row_ternary(d)] = (double)d + log2_3;
        }
    }
    k->row_off[0] = 0;
    for (size_t r = 0; r < k->rows; r++) k->row_off[r + 1] = k->row_off[r] + k->row_nb[r];
    const size_t cells = k->row_off[k->rows];
    k->k_map = reb__calloc_array(cells, sizeof *k->k_map);
    k->xc = reb__malloc_array(n, sizeof *k->xc);
    if (!k->k_map || !k->xc) goto fail;
    for (int q = 0; q < 6; q++)
        if (!(k->cell[q] = reb__malloc_array(cells, sizeof(double)))) goto fail;
    for (size_t r = 0; r < k->rows; r++)
        for (size_t j = 0; j < k->row_nb[r]; j++) {
            const size_t at = k->row_off[r] + j;
            const double bw = 0.5 * c->fs_hz / (double)k->row_nb[r];
            k->cell[0][at] = k->row_level[r];
            k->cell[1][at] = (double)r;
            k->cell[2][at] = (double)j;
            k->cell[3][at] = (double)j * bw;
            k->cell[4][at] = (double)(j + 1) * bw;
            k->cell[5][at] = ((double)j + 0.5) * bw;
        }
    size_t len = n;
    for (unsigned d = 1; d <= L; d++) {
        len /= 2;
        for (int side = 0; side < 2; side++) {
            k->depth[d][side].re = reb__malloc_array(len, sizeof(double));
            k->depth[d][side].im = reb__malloc_array(len, sizeof(double));
            if (!k->depth[d][side].re || !k->depth[d][side].im) goto fail;
        }
    }
    for (int b = 0; b < 3; b++) {
        k->tern[b].re = reb__malloc_array(n / 3, sizeof(double));
        k->tern[b].im = reb__malloc_array(n / 3, sizeof(double));
        if (!k->tern[b].re || !k->tern[b].im) goto fail;
    }
    if ((rc = reb__rfft_create(&k->ft, n, 1))) goto fail;
    rc = REB_ENOMEM;
    if (!(k->hil = reb__rfft_buf_alloc(n))) goto fail;
    /* the length of a band in each row: n halved per depth, a third of it for the three-band rows */
    k->row_len = reb__malloc_array(k->rows, sizeof *k->row_len);
    if (!k->row_len) goto fail;
    len = n;
    for (unsigned d = 0; d <= L; d++) {
        k->row_len[row_dyadic(d)] = len;
        if (d + 2 <= L) k->row_len[row_ternary(d)] = len / 3;
        len /= 2;
    }
    if (c->criterion == REB_KURTOGRAM_ENVELOPE_SPECTRUM) {
        k->es_plan = reb__calloc_array(k->rows, sizeof *k->es_plan);
        k->es_in = fftw_malloc(n * sizeof *k->es_in);
        k->es_out = fftw_malloc((n / 2 + 1) * sizeof *k->es_out);
        if (!k->es_plan || !k->es_in || !k->es_out) {
            rc = reb__error(REB_ENOMEM, "out of memory (kurtogram of %zu samples)", n);
            goto fail;
        }
        int planned = 1;
        reb__fftw_lock();
        for (size_t r = 0; r < k->rows && planned; r++) {
            k->es_plan[r] = fftw_plan_dft_r2c_1d((int)(k->row_len[r] - SKIP), k->es_in, k->es_out, FFTW_ESTIMATE);
            planned = k->es_plan[r] != NULL;
        }
        reb__fftw_unlock();
        if (!planned) {
            rc = reb__error(REB_EINTERNAL, "FFTW could not plan the envelope spectra of the kurtogram's bands");
            goto fail;
        }
    }
    design_filters(k);
    *out = k;
    return REB_OK;
fail:
    reb_kurtogram_destroy(k);
    return rc;
}

void reb_kurtogram_destroy(reb_kurtogram *k)
{
    if (!k) return;
    reb__rfft_destroy(k->ft);
    reb__rfft_buf_free(k->hil);
    reb__fftw_lock();
    for (size_t r = 0; k->es_plan && r < k->rows; r++)
        if (k->es_plan[r]) fftw_destroy_plan(k->es_plan[r]);
    reb__fftw_unlock();
    free(k->es_plan);
    fftw_free(k->es_in);
    fftw_free(k->es_out);
    free(k->row_len);
    for (unsigned d = 0; d <= REB_KURTOGRAM_MAX_LEVELS; d++)
        for (int side = 0; side < 2; side++) {
            free(k->depth[d][side].re);
            free(k->depth[d][side].im);
        }
    for (int b = 0; b < 3; b++) {
        free(k->tern[b].re);
        free(k->tern[b].im);
    }
    free(k->xc);
    for (int q = 0; q < 6; q++) free(k->cell[q]);
    free(k->k_map);
    free(k->row_level);
    free(k->row_nb);
    free(k->row_off);
    free(k);
}

/* ---- the tree ---- */

/* Node (depth d, index p) whose signal is s[len]: its three-band split, then its two children,
 * depth first (the upper child waits in its own buffer while the lower one's subtree runs). The
 * node's own kurtosis was taken by its parent (or, at depth 0, from the analytic signal). */
static void node(reb_kurtogram *k, unsigned d, size_t p, cbuf s, size_t len)
{
    const unsigned L = k->cfg.levels;
    if (d + 2 <= L) {
        double *row = k->k_map + k->row_off[row_ternary(d)];
        size_t m = split3(s, len, k->tr, k->ti, k->tern);
        for (size_t b = 0; b < 3; b++)
            row[3 * p + b] = band_value(k, row_ternary(d), k->tern[b].re, k->tern[b].im, m);
    }
    if (d == L) return;
    cbuf *c = k->depth[d + 1];
    double *row = k->k_map + k->row_off[row_dyadic(d + 1)];
    size_t m = split2(s, len, k->hr, k->hi, c[0], c[1]);
    for (size_t side = 0; side < 2; side++) {
        row[2 * p + side] = band_value(k, row_dyadic(d + 1), c[side].re, c[side].im, m);
        node(k, d + 1, 2 * p + side, c[side], m);
    }
}

/* Level 0: the analytic signal xc + j H{xc} (Hilbert transform by FFT, the envelope's). */
static double level0(reb_kurtogram *k)
{
    const size_t n = k->cfg.n;
    memcpy(k->hil, k->xc, n * sizeof *k->hil);
    reb__rfft_hilbert_transform(k->ft, k->hil, 1);
    const double inv_n = 1.0 / (double)n;
    for (size_t i = 0; i < n; i++) k->hil[i] *= inv_n;
    return band_value(k, 0, k->xc, k->hil, n);
}

static void band_of(const reb_kurtogram *k, size_t row, size_t band, reb_kurtogram_band *b)
{
    const size_t nb = k->row_nb[row];
    b->row = row;
    b->band = band;
    b->level = k->row_level[row];
    b->bw_hz = 0.5 * k->cfg.fs_hz / (double)nb;
    b->lo_hz = (double)band * b->bw_hz;
    b->hi_hz = (double)(band + 1) * b->bw_hz;
    b->fc_hz = 0.5 * (b->lo_hz + b->hi_hz);
    b->kurtosis = k->k_map[k->row_off[row] + band];
}

int reb_kurtogram_execute(reb_kurtogram *k, const double *x, reb_kurtogram_band *best)
{
    assert(k && x);
    const size_t n = k->cfg.n;
    int rc = reb__check_finite(x, n, "kurtogram input");
    if (rc) return rc;
    double mean = 0.0;
    for (size_t i = 0; i < n; i++) mean += x[i];
    mean /= (double)n;
    double ms = 0.0;
    for (size_t i = 0; i < n; i++) {
        k->xc[i] = x[i] - mean;
        ms += k->xc[i] * k->xc[i];
    }
    k->power_floor = POWER_FLOOR * ms / (double)n;
    k->k_map[0] = level0(k);
    /* The tree starts from the analytic signal (kurtogram.h): no negative-frequency image leaks
     * into the bands at DC and at Nyquist. */
    cbuf z = {k->xc, k->hil};
    node(k, 0, 0, z, n);

    const double fhi = k->cfg.f_hi_hz > 0.0 ? k->cfg.f_hi_hz : 0.5 * k->cfg.fs_hz;
    int found = 0;
    reb_kurtogram_band top, b;
    memset(&top, 0, sizeof top);
    for (size_t r = 0; r < k->rows; r++)
        for (size_t j = 0; j < k->row_nb[r]; j++) {
            band_of(k, r, j, &b);
            /* Edges are multiples of fs / 2^(levels+1) / 3: compare with a relative slack. */
            const double eps = 1e-9 * k->cfg.fs_hz;
            if (b.bw_hz + eps < k->cfg.min_bw_hz || b.lo_hz + eps < k->cfg.f_lo_hz || b.hi_hz > fhi + eps)
                continue;
            if (!found || b.kurtosis > top.kurtosis) top = b;
            found = 1;
        }
    if (best) *best = top;
    if (!found)
        return reb__error(REB_ENODATA, "kurtogram: no band at least %g Hz wide lies within %g..%g Hz",
                          k->cfg.min_bw_hz, k->cfg.f_lo_hz, fhi);
    return REB_OK;
}

size_t reb_kurtogram_rows(const reb_kurtogram *k) { return k->rows; }
double reb_kurtogram_row_level(const reb_kurtogram *k, size_t row)
{
    assert(row < k->rows);
    return k->row_level[row];
}
size_t reb_kurtogram_row_bands(const reb_kurtogram *k, size_t row)
{
    assert(row < k->rows);
    return k->row_nb[row];
}
const double *reb_kurtogram_row(const reb_kurtogram *k, size_t row)
{
    assert(row < k->rows);
    return k->k_map + k->row_off[row];
}
const reb_kurtogram_config *reb_kurtogram_config_get(const reb_kurtogram *k) { return &k->cfg; }

void reb_kurtogram_table(const reb_kurtogram *k, reb_results_table *t, reb_results_column *cols)
{
    assert(k && t && cols);
    static const char *const names[6] = {"level", "row", "band", "lo_hz", "hi_hz", "fc_hz"};
    static const char *const units[6] = {"1", "1", "1", "Hz", "Hz", "Hz"};
    for (int q = 0; q < 6; q++) cols[q] = (reb_results_column){names[q], units[q], k->cell[q]};
    cols[6] = (reb_results_column){"kurtosis", "1", k->k_map};
    memset(t, 0, sizeof *t);
    t->name = "kurtogram";
    t->description = "fast kurtogram (Antoni 2007): kurtosis of the complex envelope per level and band";
    t->n = k->row_off[k->rows];
    t->n_columns = REB_KURTOGRAM_TABLE_COLUMNS;
    t->columns = cols;
}

int reb_kurtogram_band_get(const reb_kurtogram *k, size_t row, size_t band, reb_kurtogram_band *b)
{
    assert(k && b);
    if (row >= k->rows || band >= k->row_nb[row])
        return reb__error(REB_ERANGE, "kurtogram: band %zu of row %zu does not exist", band, row);
    band_of(k, row, band, b);
    return REB_OK;
}

size_t reb_kurtogram_grid_cols(const reb_kurtogram *k) { return (size_t)3 << k->cfg.levels; }

void reb_kurtogram_grid(const reb_kurtogram *k, double *grid)
{
    assert(k && grid);
    const size_t cols = reb_kurtogram_grid_cols(k);
    for (size_t r = 0; r < k->rows; r++) {
        const size_t nb = k->row_nb[r];
        const double *row = k->k_map + k->row_off[r];
        /* cols is a multiple of nb: 3 2^L / 2^k or 3 2^L / (3 2^j) */
        for (size_t c = 0; c < cols; c++) grid[r * cols + c] = row[c * nb / cols];
    }
}

/* ---- STFT spectral kurtosis ---- */

reb_sk_config reb_sk_config_default(size_t n, double fs_hz, size_t window)
{
    reb_sk_config c;
    memset(&c, 0, sizeof c);
    c.n = n;
    c.fs_hz = fs_hz;
    c.window = window;
    c.hop = window / 4 ? window / 4 : 1;
    return c;
}

int reb_sk_create(reb_sk **out, const reb_sk_config *cfg)
{
    assert(out && cfg);
    *out = NULL;
    const reb_sk_config *c = cfg;
    if (!isfinite(c->fs_hz) || c->fs_hz <= 0.0)
        return reb__error(REB_EINVAL, "spectral kurtosis: sample rate %g Hz must be finite and > 0", c->fs_hz);
    if (c->window < 4 || c->window > (size_t)INT_MAX)
        return reb__error(REB_EINVAL, "spectral kurtosis: window %zu is outside 4..%d", c->window, INT_MAX);
    if (c->n < c->window)
        return reb__error(REB_EINVAL, "spectral kurtosis: record of %zu samples is shorter than the window %zu",
                          c->n, c->window);
    if (c->hop < 1 || c->hop > c->window)
        return reb__error(REB_EINVAL, "spectral kurtosis: hop %zu is outside 1..%zu", c->hop, c->window);
    reb_sk *s = calloc(1, sizeof *s);
    if (!s) return reb__error(REB_ENOMEM, "out of memory (spectral kurtosis)");
    s->cfg = *c;
    const size_t nb = reb_spectrum_len(c->window);
    s->w = reb__malloc_array(c->window, sizeof *s->w);
    s->frame = fftw_malloc(c->window * sizeof *s->frame);
    s->out = fftw_malloc(nb * sizeof *s->out);
    s->m2 = reb__malloc_array(nb, sizeof *s->m2);
    s->m4 = reb__malloc_array(nb, sizeof *s->m4);
    if (!s->w || !s->frame || !s->out || !s->m2 || !s->m4) {
        reb_sk_destroy(s);
        return reb__error(REB_ENOMEM, "out of memory (spectral kurtosis, window %zu)", c->window);
    }
    (void)reb_window_fill(REB_WINDOW_HANN, s->w, c->window);
    reb__fftw_lock();
    s->plan = fftw_plan_dft_r2c_1d((int)c->window, s->frame, s->out, FFTW_ESTIMATE);
    reb__fftw_unlock();
    if (!s->plan) {
        reb_sk_destroy(s);
        return reb__error(REB_EINTERNAL, "FFTW could not plan a transform of %zu samples", c->window);
    }
    *out = s;
    return REB_OK;
}

void reb_sk_destroy(reb_sk *s)
{
    if (!s) return;
    reb__fftw_lock();
    if (s->plan) fftw_destroy_plan(s->plan);
    reb__fftw_unlock();
    fftw_free(s->frame);
    fftw_free(s->out);
    free(s->w);
    free(s->m2);
    free(s->m4);
    free(s);
}

int reb_sk_execute(reb_sk *s, const double *x, double *sk, size_t *n_frames)
{
    assert(s && x && sk);
    const reb_sk_config *c = &s->cfg;
    int rc = reb__check_finite(x, c->n, "spectral kurtosis input");
    if (rc) return rc;
    const size_t nb = reb_spectrum_len(c->window), frames = 1 + (c->n - c->window) / c->hop;
    double mean = 0.0;
    for (size_t i = 0; i < c->n; i++) mean += x[i];
    mean /= (double)c->n;
    memset(s->m2, 0, nb * sizeof *s->m2);
    memset(s->m4, 0, nb * sizeof *s->m4);
    for (size_t f = 0; f < frames; f++) {
        const double *seg = x + f * c->hop;
        for (size_t i = 0; i < c->window; i++) s->frame[i] = (seg[i] - mean) * s->w[i];
        fftw_execute(s->plan);
        for (size_t j = 0; j < nb; j++) {
            double p = s->out[j][0] * s->out[j][0] + s->out[j][1] * s->out[j][1];
            s->m2[j] += p;
            s->m4[j] += p * p;
        }
    }
    double top = 0.0;
    for (size_t j = 0; j < nb; j++) top = fmax(top, s->m2[j]);
    for (size_t j = 0; j < nb; j++) {
        double m2 = s->m2[j] / (double)frames, m4 = s->m4[j] / (double)frames;
        sk[j] = (s->m2[j] > POWER_FLOOR * top && m2 > 0.0) ? m4 / (m2 * m2) - 2.0 : 0.0;
    }
    if (n_frames) *n_frames = frames;
    return REB_OK;
}
