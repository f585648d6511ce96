/* Fault-class evidence: comb scores over a median noise floor with a common slip, the exact null of
 * the leave-the-strongest-out statistic, the class verdict. Definitions: include/rebsim/diagnose.h;
 * reasoning and calibration: docs/diagnose.md.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/diagnose.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "core/error_internal.h"

#define MIN_FLOOR_BINS 16
#define LN2 0.69314718055994530942
#define LN10 2.30258509299404568402
#define SF_TAIL_T 2000.0

struct reb_diag {
    reb_diag_config cfg;
    size_t n;
    double df;
    size_t k_lo, k_hi;     /* usable bins [k_lo, k_hi] */
    unsigned char *mask;   /* [n] 1 = near a shaft harmonic */
    unsigned char *excl;   /* [n] scratch: the slip ranges of the current comb's members */
    double *tmp;           /* [n] scratch for the medians */
};

/* One member while a comb is scored. */
typedef struct {
    unsigned h;
    int s;
    double c0, half;       /* nominal position, slip half-range (axis units) */
    double floor;          /* the j-th smallest of nf floor bins */
    size_t nf, j;
} member;

const char *reb_diag_class_name(int c)
{
    static const char *const names[] = {"outer", "inner", "ball", "cage"};
    if (c == REB_DIAG_NONE) return "none";
    return (c >= 0 && c < REB_DIAG_NCLASSES) ? names[c] : NULL;
}

const char *reb_diag_class_label(int c)
{
    static const char *const names[] = {"outer race", "inner race", "rolling element", "cage"};
    if (c == REB_DIAG_NONE) return "no fault found";
    return (c >= 0 && c < REB_DIAG_NCLASSES) ? names[c] : NULL;
}

reb_diag_config reb_diag_config_default(double shaft_rate)
{
    reb_diag_config c;
    memset(&c, 0, sizeof c);
    c.shaft_rate = shaft_rate;
    c.tol_rel = 0.02;
    c.tol_bins = 1;
    c.shaft_tol_rel = 0.002;
    c.shaft_mask_bins = 1;
    c.floor_rel = 0.25;
    c.floor_bins = 100;
    c.harmonics = 5;
    c.sidebands = 1;
    c.alpha = 0.01;
    return c;
}

static int check_config(const reb_diag_config *c)
{
    if (!(c->shaft_rate > 0.0) || !isfinite(c->shaft_rate))
        return reb__error(REB_EINVAL, "diagnose: shaft rate %g must be finite and > 0", c->shaft_rate);
    if (!(c->tol_rel >= 0.0 && c->tol_rel < 0.2))
        return reb__error(REB_EINVAL, "diagnose: slip tolerance %g must lie in [0, 0.2)", c->tol_rel);
    if (c->tol_bins > REB_DIAG_MAX_WINDOW)
        return reb__error(REB_EINVAL, "diagnose: line window %u bins exceeds %u", c->tol_bins, REB_DIAG_MAX_WINDOW);
    if (!(c->shaft_tol_rel >= 0.0) || !isfinite(c->shaft_tol_rel))
        return reb__error(REB_EINVAL, "diagnose: shaft mask tolerance %g must be >= 0", c->shaft_tol_rel);
    if (!(c->floor_rel > 0.0) || !isfinite(c->floor_rel))
        return reb__error(REB_EINVAL, "diagnose: floor width %g must be > 0", c->floor_rel);
    if (c->floor_bins < MIN_FLOOR_BINS)
        return reb__error(REB_EINVAL, "diagnose: floor_bins %u must be >= %d", c->floor_bins, MIN_FLOOR_BINS);
    if (!(c->f_min >= 0.0) || !isfinite(c->f_min) || !(c->f_max >= 0.0) || !isfinite(c->f_max) ||
        (c->f_max > 0.0 && c->f_max <= c->f_min))
        return reb__error(REB_EINVAL, "diagnose: usable range %g..%g must be finite with f_max > f_min (0 = "
                          "to the last bin)", c->f_min, c->f_max);
    if (c->harmonics < 1 || c->harmonics > REB_DIAG_MAX_HARMONICS)
        return reb__error(REB_EINVAL, "diagnose: harmonics %u is outside 1..%u", c->harmonics,
                          REB_DIAG_MAX_HARMONICS);
    if (c->sidebands > REB_DIAG_MAX_SIDEBANDS)
        return reb__error(REB_EINVAL, "diagnose: sidebands %u is outside 0..%u", c->sidebands,
                          REB_DIAG_MAX_SIDEBANDS);
    if (!(c->alpha > 0.0 && c->alpha < 1.0))
        return reb__error(REB_EINVAL, "diagnose: alpha %g must lie in (0, 1)", c->alpha);
    return REB_OK;
}

int reb_diag_create(reb_diag **out, size_t n_bins, double df, const reb_diag_config *cfg)
{
    assert(out && cfg);
    *out = NULL;
    int rc = check_config(cfg);
    if (rc) return rc;
    if (n_bins < 8) return reb__error(REB_EINVAL, "diagnose: a spectrum of %zu bins is too short (>= 8)", n_bins);
    if (!(df > 0.0) || !isfinite(df)) return reb__error(REB_EINVAL, "diagnose: bin spacing %g must be > 0", df);
    reb_diag *d = calloc(1, sizeof *d);
    if (!d) return reb__error(REB_ENOMEM, "out of memory (diagnose)");
    d->cfg = *cfg;
    d->n = n_bins;
    d->df = df;
    d->mask = reb__calloc_array(n_bins, 1);
    d->excl = reb__calloc_array(n_bins, 1);
    d->tmp = reb__malloc_array(n_bins, sizeof *d->tmp);
    if (!d->mask || !d->excl || !d->tmp) {
        reb_diag_destroy(d);
        return REB_ENOMEM;
    }
    double klo = fmax(2.0, ceil(cfg->f_min / df - 1e-9));
    double khi = cfg->f_max > 0.0 ? floor(cfg->f_max / df + 1e-9) : (double)(n_bins - 1);
    if (khi > (double)(n_bins - 1)) khi = (double)(n_bins - 1);
    if (khi < klo + 8) {
        reb_diag_destroy(d);
        return reb__error(REB_EINVAL, "diagnose: the usable range %g..%g holds fewer than 8 bins of %g",
                          cfg->f_min, cfg->f_max, df);
    }
    d->k_lo = (size_t)klo;
    d->k_hi = (size_t)khi;
    /* Step 1: shaft harmonics k fr, +- max(shaft_mask_bins, shaft_tol_rel k fr). */
    const double fr = cfg->shaft_rate;
    for (double k = 1.0; k * fr <= (double)(n_bins - 1) * df + fr; k += 1.0) {
        double c = k * fr, hw = fmax((double)cfg->shaft_mask_bins * df, cfg->shaft_tol_rel * c);
        double a = ceil((c - hw) / df - 1e-9), b = floor((c + hw) / df + 1e-9);
        for (double j = fmax(a, 0.0); j <= b && j < (double)n_bins; j += 1.0) d->mask[(size_t)j] = 1;
    }
    *out = d;
    return REB_OK;
}

void reb_diag_destroy(reb_diag *d)
{
    if (!d) return;
    free(d->mask);
    free(d->excl);
    free(d->tmp);
    free(d);
}

/* ---- step 5: ln P(sum of m iid Exp(1) minus their max > t) ----
 * The statistic is a sum of m - 1 exponentials of rates lambda_i = (m - i + 1) / (m - i) in (1, 2]:
 * the absorption time of a chain of m - 1 phases. Uniformisation at rate 2: Q(t) = sum_k
 * Pois(k; 2 t) u_k with u_k the probability that the discretised chain (stay 1 - lambda_i / 2,
 * advance lambda_i / 2) is not absorbed after k steps; all terms positive, summed in logs. */
double reb_diag_log_sf(double t, size_t m)
{
    if (m < 2 || !(t > 0.0)) return 0.0;
    const size_t p = m - 1;
    if (t > SF_TAIL_T) {
        /* the smallest rate dominates: Q ~ C_1 exp(-lambda_1 t), C_1 = prod_{j > 1} l_j / (l_j - l_1) */
        const double l1 = (double)m / (double)(m - 1);
        double lc = 0.0;
        for (size_t i = 2; i <= p; i++) {
            double li = (double)(m - i + 1) / (double)(m - i);
            lc += log(li / (li - l1));
        }
        return lc - l1 * t;
    }
    double v[REB_DIAG_MAX_LINES], stay[REB_DIAG_MAX_LINES], go[REB_DIAG_MAX_LINES];
    assert(p <= REB_DIAG_MAX_LINES);
    for (size_t i = 0; i < p; i++) {
        double li = (double)(m - i) / (double)(m - i - 1); /* lambda_(i+1) */
        go[i] = li / 2.0;
        stay[i] = 1.0 - go[i];
        v[i] = 0.0;
    }
    v[0] = 1.0;
    const double mu = 2.0 * t, lmu = log(mu);
    const size_t kmax = (size_t)(mu + 40.0 * sqrt(mu) + 100.0);
    double lscale = 0.0, acc_max = -INFINITY, acc = 0.0;
    for (size_t k = 0; k <= kmax; k++) {
        double sum = 0.0;
        for (size_t i = 0; i < p; i++) sum += v[i];
        if (!(sum > 0.0)) break;
        double term = -mu + (double)k * lmu - lgamma((double)k + 1.0) + log(sum) + lscale;
        if (term > acc_max) {
            acc = acc * exp(acc_max - term) + 1.0;
            acc_max = term;
        } else {
            acc += exp(term - acc_max);
        }
        /* one step of the chain, then renormalise (the scale goes to lscale) */
        for (size_t i = p; i-- > 0;) v[i] = v[i] * stay[i] + (i ? v[i - 1] * go[i - 1] : 0.0);
        double s2 = 0.0;
        for (size_t i = 0; i < p; i++) s2 += v[i];
        if (!(s2 > 0.0)) break;
        lscale += log(s2);
        for (size_t i = 0; i < p; i++) v[i] /= s2;
    }
    double r = acc_max + log(acc);
    return r < 0.0 ? r : 0.0;
}

/* ln E[V^s] for V ~ Beta(a, b). */
static double ln_beta_moment(double a, double b, double s)
{
    return lgamma(a + s) - lgamma(a) + lgamma(a + b) - lgamma(a + b + s);
}

/* Step 4: L = -ln p for a line r times the floor, the largest of k bins, the floor being the j-th
 * smallest of nf bins. For Rayleigh bins (scale sigma) the floor's CDF value U is Beta(j, nf - j + 1)
 * and floor^2 = -2 sigma^2 ln(1 - U), so P(a > r floor | floor) = (1 - U)^(r^2) = V^(r^2) with
 * V ~ Beta(nf - j + 1, j); over k bins and the floor's distribution
 *     p = sum_{i=1..k} (-1)^(i+1) C(k, i) E[V^(i r^2)],
 * exact for any nf (it tends to 1 - (1 - 2^(-r^2))^k as nf grows). */
static double line_evidence(double r, size_t k, size_t nf, size_t j)
{
    if (!(r > 0.0) || k == 0) return 0.0;
    const double a = (double)(nf - j + 1), b = (double)j, s = r * r;
    double lt[2 * REB_DIAG_MAX_WINDOW + 3], lc = 0.0;
    if (k > 2 * REB_DIAG_MAX_WINDOW + 2) k = 2 * REB_DIAG_MAX_WINDOW + 2; /* a cell holds at most 2 w + 2 bins */
    for (size_t i = 1; i <= k; i++) {
        lc += log((double)(k - i + 1) / (double)i); /* ln C(k, i) */
        lt[i] = lc + ln_beta_moment(a, b, (double)i * s);
    }
    double lp;
    if (k == 1 || lt[2] - lt[1] < -40.0) {
        lp = lt[1]; /* the first term holds it all */
    } else {
        double p = 0.0;
        for (size_t i = 1; i <= k; i++) p += ((i & 1) ? 1.0 : -1.0) * exp(lt[i]);
        lp = p > 0.0 ? log(p) : lt[1];
    }
    return lp < 0.0 ? -lp : 0.0;
}

/* The j-th smallest (1-based) of x[n], reordering x (Hoare's selection). */
static double select_kth(double *x, size_t n, size_t j)
{
    size_t lo = 0, hi = n - 1, k = j - 1;
    while (lo < hi) {
        const double pivot = x[lo + (hi - lo) / 2];
        size_t i = lo, e = hi;
        for (;;) {
            while (x[i] < pivot) i++;
            while (x[e] > pivot) e--;
            if (i >= e) break;
            const double t = x[i];
            x[i] = x[e];
            x[e] = t;
            i++;
            e--;
        }
        if (k <= e) hi = e;
        else lo = e + 1;
    }
    return x[k];
}

static int check_comb(const reb_diag_comb *c)
{
    if (!(c->f1 > 0.0) || !isfinite(c->f1))
        return reb__error(REB_EINVAL, "diagnose: comb fundamental %g must be finite and > 0", c->f1);
    if (c->harmonics < 1 || c->harmonics > REB_DIAG_MAX_HARMONICS)
        return reb__error(REB_EINVAL, "diagnose: comb harmonics %u is outside 1..%u", c->harmonics,
                          REB_DIAG_MAX_HARMONICS);
    if (c->sidebands > REB_DIAG_MAX_SIDEBANDS)
        return reb__error(REB_EINVAL, "diagnose: comb sidebands %u is outside 0..%u", c->sidebands,
                          REB_DIAG_MAX_SIDEBANDS);
    if (c->sidebands && (!(c->f_mod > 0.0) || !isfinite(c->f_mod)))
        return reb__error(REB_EINVAL, "diagnose: sideband spacing %g must be finite and > 0", c->f_mod);
    return REB_OK;
}

static int check_amp(const reb_diag *d, const double *amp)
{
    for (size_t k = 0; k < d->n; k++)
        if (!(amp[k] >= 0.0) || !isfinite(amp[k]))
            return reb__error(REB_EINVAL, "diagnose: spectrum bin %zu is %g (must be finite and >= 0)", k, amp[k]);
    return REB_OK;
}

/* Bin range [a, b] of the axis interval [lo, hi], clipped to the usable bins; 0 when empty. */
static int bins_of(const reb_diag *d, double lo, double hi, size_t *a, size_t *b)
{
    double ka = fmax(ceil(lo / d->df - 1e-9), (double)d->k_lo);
    double kb = fmin(floor(hi / d->df + 1e-9), (double)d->k_hi);
    if (kb < ka) return 0;
    *a = (size_t)ka;
    *b = (size_t)kb;
    return 1;
}

/* Step 6's search of one member in one slip cell [e_lo, e_hi]: the largest amp over the usable
 * unmasked bins whose centres lie within half a bin of the positions the cell's slips give it
 * (a zeroth-harmonic member, which does not slip: within tol_bins of its position); *k = their
 * count, *kb = the bin of the largest (the nearest bin when none). */
static double cell_max(const reb_diag *d, const double *amp, const member *e, const reb_diag_comb *comb, double e_lo,
                       double e_hi, size_t *k, size_t *kb)
{
    const double df = d->df;
    double a, b;
    if (e->h == 0) {
        const double kc = round(e->s * comb->f_mod / df);
        a = kc - (double)d->cfg.tol_bins;
        b = kc + (double)d->cfg.tol_bins;
    } else {
        const double p_lo = e->h * comb->f1 * (1.0 + e_lo) + e->s * comb->f_mod;
        const double p_hi = e->h * comb->f1 * (1.0 + e_hi) + e->s * comb->f_mod;
        a = floor(p_lo / df - 0.5) + 1.0; /* bins k with p_lo - df/2 < k df < p_hi + df/2 */
        b = ceil(p_hi / df + 0.5) - 1.0;
        if (b < a) b = a;
    }
    double a_max = 0.0;
    *k = 0;
    *kb = (size_t)fmax(0.5 * (a + b), 0.0);
    for (double j = a; j <= b; j += 1.0) {
        if (j < (double)d->k_lo || j > (double)d->k_hi || d->mask[(size_t)j]) continue;
        if (*k == 0 || amp[(size_t)j] > a_max) {
            a_max = amp[(size_t)j];
            *kb = (size_t)j;
        }
        (*k)++;
    }
    return a_max;
}

static int comb_score(reb_diag *d, const double *amp, const reb_diag_comb *comb, reb_diag_comb_result *res)
{
    const reb_diag_config *c = &d->cfg;
    const double df = d->df, w = (double)c->tol_bins;
    member mem[REB_DIAG_MAX_LINES];
    size_t n_all = 0, m = 0;
    memset(res, 0, sizeof *res);
    const int smax = comb->sidebands ? (int)comb->sidebands : 0;
    /* Step 2 (all members, for the floor exclusions) */
    for (unsigned h = comb->zeroth && smax ? 0 : 1; h <= comb->harmonics; h++)
        for (int s = h ? -smax : 1; s <= smax; s++) {
            member *e = &mem[n_all++];
            e->h = h;
            e->s = s;
            e->c0 = h * comb->f1 + s * comb->f_mod;
            e->half = c->tol_rel * h * comb->f1 + w * df;
            e->floor = -1.0;
        }
    for (size_t i = 0; i < n_all; i++) {
        size_t a, b;
        if (bins_of(d, fmax(0.0, mem[i].c0 - mem[i].half), mem[i].c0 + mem[i].half, &a, &b))
            for (size_t k = a; k <= b; k++) d->excl[k] = 1;
    }
    /* Steps 2-3: members inside the usable range, each with its floor; kept in comb order */
    const double lo_ok = (double)d->k_lo * df - 1e-9 * df, hi_ok = (double)d->k_hi * df + 1e-9 * df;
    const double W = fmax(c->floor_rel * comb->f1, 0.5 * (double)c->floor_bins * df);
    member use[REB_DIAG_MAX_LINES];
    for (size_t i = 0; i < n_all; i++) {
        member *e = &mem[i];
        if (e->c0 - e->half < lo_ok || e->c0 + e->half > hi_ok) continue;
        size_t a, b, cnt = 0;
        if (!bins_of(d, e->c0 - W, e->c0 + W, &a, &b)) continue;
        for (size_t k = a; k <= b; k++)
            if (!d->mask[k] && !d->excl[k]) d->tmp[cnt++] = amp[k];
        if (cnt < MIN_FLOOR_BINS) continue;
        const size_t j = (cnt + 1) / 2; /* the median (the lower one of an even count) */
        double fl = select_kth(d->tmp, cnt, j);
        if (!(fl > 0.0)) continue;
        e->floor = fl;
        e->nf = cnt;
        e->j = j;
        use[m++] = *e;
    }
    for (size_t i = 0; i < n_all; i++) {
        size_t a, b;
        if (bins_of(d, fmax(0.0, mem[i].c0 - mem[i].half), mem[i].c0 + mem[i].half, &a, &b))
            memset(d->excl + a, 0, b - a + 1);
    }
    res->n_members = m;
    res->n_lines = m;
    if (m < 2) {
        for (size_t i = 0; i < m; i++) {
            res->lines[i].harmonic = use[i].h;
            res->lines[i].sideband = use[i].s;
            res->lines[i].position = use[i].c0;
            res->lines[i].floor = use[i].floor;
        }
        return REB_OK;
    }
    /* Step 6: the slip range in cells. The top member's bins over [-tol, +tol] (+- w bins) are cut
     * into cells of 2 w + 1 bins; each cell is the slip interval that keeps the top member inside
     * its bins, and every member is searched over the bins its position takes in that interval. */
    /* the top member: the largest harmonic (the one the slip moves most), then the highest position */
    size_t top = 0;
    for (size_t i = 1; i < m; i++)
        if (use[i].h > use[top].h || (use[i].h == use[top].h && use[i].s > use[top].s)) top = i;
    const double ht = (double)use[top].h * comb->f1, st = (double)use[top].s * comb->f_mod;
    const double B0 = round((ht * (1.0 - c->tol_rel) + st) / df) - w, B1 = round((ht * (1.0 + c->tol_rel) + st) / df) + w;
    const double cw = 2.0 * w + 1.0;
    const size_t n_cells = use[top].h ? (size_t)ceil((B1 - B0 + 1.0) / cw) : 1;
    double best_t = -1.0, best_lo = 0.0, best_hi = 0.0;
    for (size_t j = 0; j < n_cells; j++) {
        double e_lo = 0.0, e_hi = 0.0;
        if (use[top].h) {
            const double b_lo = B0 + (double)j * cw, b_hi = fmin(b_lo + cw - 1.0, B1);
            e_lo = ((b_lo - 0.5) * df - st) / ht - 1.0;
            e_hi = ((b_hi + 0.5) * df - st) / ht - 1.0;
        }
        double sum = 0.0, top_l = 0.0;
        for (size_t i = 0; i < m; i++) {
            size_t kk, kb;
            const double a_max = cell_max(d, amp, &use[i], comb, e_lo, e_hi, &kk, &kb);
            const double L = line_evidence(a_max / use[i].floor, kk, use[i].nf, use[i].j);
            sum += L;
            top_l = fmax(top_l, L);
        }
        if (sum - top_l > best_t) {
            best_t = sum - top_l;
            best_lo = e_lo;
            best_hi = e_hi;
        }
    }
    double lp = reb_diag_log_sf(best_t, m) / LN10 + log10((double)n_cells);
    if (!(lp < 0.0)) lp = 0.0;
    res->log10_p = lp;
    res->score = lp < 0.0 ? -lp : 0.0;
    res->slip = 0.5 * (best_lo + best_hi);
    res->statistic = best_t;
    res->n_slips = n_cells;
    /* the lines of the best cell */
    for (size_t i = 0; i < m; i++) {
        reb_diag_line *l = &res->lines[i];
        l->harmonic = use[i].h;
        l->sideband = use[i].s;
        l->position = use[i].h * comb->f1 * (1.0 + res->slip) + use[i].s * comb->f_mod;
        l->floor = use[i].floor;
        size_t kk, kbest;
        l->amplitude = cell_max(d, amp, &use[i], comb, best_lo, best_hi, &kk, &kbest);
        l->f_found = (double)kbest * df;
        l->ratio = l->amplitude / l->floor;
        l->log10_p = -line_evidence(l->ratio, kk, use[i].nf, use[i].j) / LN10;
    }
    return REB_OK;
}

int reb_diag_comb_score(reb_diag *d, const double *amp, const reb_diag_comb *comb, reb_diag_comb_result *res)
{
    assert(d && amp && comb && res);
    int rc = check_comb(comb);
    if (!rc) rc = check_amp(d, amp);
    if (rc) return rc;
    return comb_score(d, amp, comb, res);
}

int reb_diag_execute(reb_diag *d, const double *amp, const reb_bearing_orders *o, reb_diag_report *rep)
{
    assert(d && amp && o && rep);
    const double ord[4] = {o->bpfo, o->bpfi, o->bsf, o->ftf};
    static const char *const oname[4] = {"BPFO", "BPFI", "BSF", "FTF"};
    for (int i = 0; i < 4; i++)
        if (!(ord[i] > 0.0) || !isfinite(ord[i]))
            return reb__error(REB_EINVAL, "diagnose: bearing order %s = %g must be finite and > 0", oname[i], ord[i]);
    int rc = check_amp(d, amp);
    if (rc) return rc;
    memset(rep, 0, sizeof *rep);
    const double fr = d->cfg.shaft_rate;
    const unsigned H = d->cfg.harmonics, S = d->cfg.sidebands;
    rep->comb[REB_DIAG_OUTER] = (reb_diag_comb){o->bpfo * fr, H, 0.0, 0, 0};
    rep->comb[REB_DIAG_INNER] = (reb_diag_comb){o->bpfi * fr, H, fr, S, 0};
    rep->comb[REB_DIAG_BALL] = (reb_diag_comb){o->bsf * fr, H, o->ftf * fr, S, 1};
    rep->comb[REB_DIAG_CAGE] = (reb_diag_comb){o->ftf * fr, H, 0.0, 0, 0};
    rep->best = REB_DIAG_NONE;
    for (int c = 0; c < REB_DIAG_NCLASSES; c++) {
        if ((rc = comb_score(d, amp, &rep->comb[c], &rep->cls[c]))) return rc;
        rep->tested[c] = rep->cls[c].n_members >= 2;
        if (!rep->tested[c]) continue;
        rep->n_tested++;
        if (rep->best == REB_DIAG_NONE || rep->cls[c].score > rep->cls[rep->best].score) rep->best = c;
    }
    rep->threshold = rep->n_tested ? -log10(d->cfg.alpha / (double)rep->n_tested) : INFINITY;
    rep->verdict = (rep->best != REB_DIAG_NONE && rep->cls[rep->best].score > rep->threshold) ? rep->best
                                                                                               : REB_DIAG_NONE;
    return REB_OK;
}
