/* Cepstral pre-whitening: y = IDFT(X / |X|), unit mean square (include/rebsim/prewhiten.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/prewhiten.h"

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

struct reb_prewhiten {
    size_t n;
    double *buf;        /* [2 (n/2 + 1)]: the record, its half spectrum, the result (in place) */
    fftw_complex *spec; /* = buf */
    fftw_plan fwd, inv;
};

int reb_prewhiten_create(reb_prewhiten **out, size_t n)
{
    assert(out);
    *out = NULL;
    if (n < 4 || n > (size_t)INT_MAX)
        return reb__error(REB_EINVAL, "pre-whitening: record length %zu is outside 4..%d", n, INT_MAX);
    reb_prewhiten *p = calloc(1, sizeof *p);
    if (!p) return reb__error(REB_ENOMEM, "out of memory (pre-whitening)");
    p->n = n;
    p->spec = fftw_malloc(reb_spectrum_len(n) * sizeof *p->spec);
    p->buf = (double *)p->spec;
    if (!p->spec) {
        reb_prewhiten_destroy(p);
        return reb__error(REB_ENOMEM, "out of memory (pre-whitening of %zu samples)", n);
    }
    reb__fftw_lock();
    p->fwd = fftw_plan_dft_r2c_1d((int)n, p->buf, p->spec, FFTW_ESTIMATE);
    p->inv = fftw_plan_dft_c2r_1d((int)n, p->spec, p->buf, FFTW_ESTIMATE);
    reb__fftw_unlock();
    if (!p->fwd || !p->inv) {
        reb_prewhiten_destroy(p);
        return reb__error(REB_EINTERNAL, "FFTW could not plan the transforms of %zu samples", n);
    }
    *out = p;
    return REB_OK;
}

void reb_prewhiten_destroy(reb_prewhiten *p)
{
    if (!p) return;
    reb__fftw_lock();
    if (p->fwd) fftw_destroy_plan(p->fwd);
    if (p->inv) fftw_destroy_plan(p->inv);
    reb__fftw_unlock();
    fftw_free(p->spec);
    free(p);
}

size_t reb_prewhiten_n(const reb_prewhiten *p) { return p->n; }

int reb_prewhiten_execute(reb_prewhiten *p, const double *x, double *y)
{
    assert(p && x && y);
    const size_t n = p->n, nb = reb_spectrum_len(n);
    int rc = reb__check_finite(x, n, "pre-whitening input");
    if (rc) return rc;
    memcpy(p->buf, x, n * sizeof *x);
    fftw_execute(p->fwd);
    /* Unit magnitude, phase kept; DC and Nyquist (real bins, no phase to keep) dropped. m counts
     * the non-zero bins of the two-sided spectrum (each interior bin twice). */
    double m = 0.0;
    for (size_t k = 0; k < nb; k++) {
        const double a = hypot(p->spec[k][0], p->spec[k][1]);
        if (k == 0 || (n % 2 == 0 && k == n / 2) || !(a > 0.0)) {
            p->spec[k][0] = p->spec[k][1] = 0.0;
            continue;
        }
        p->spec[k][0] /= a;
        p->spec[k][1] /= a;
        m += 2.0;
    }
    if (m == 0.0)
        return reb__error(REB_ENODATA, "pre-whitening: the record is constant (only DC to whiten)");
    fftw_execute(p->inv);
    const double g = 1.0 / sqrt(m);
    for (size_t i = 0; i < n; i++) y[i] = g * p->buf[i];
    return REB_OK;
}
