/* Cepstral pre-whitening: y = IDFT(X / |X|), unit mean square (include/rebsim/prewhiten.h), on the
 * analysis chain's real-transform engine (rfft_internal.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include "rebsim/prewhiten.h"

#include <assert.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/analysis_internal.h"
#include "analysis/rfft_internal.h"
#include "core/error_internal.h"

struct reb_prewhiten {
    size_t n;
    reb__rfft *t;
    double *buf; /* [reb__rfft_buflen(n)]: the record, its spectrum, the result (in place) */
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
    int rc = reb__rfft_create(&p->t, n, 1);
    if (!rc && !(p->buf = reb__rfft_buf_alloc(n))) rc = REB_ENOMEM;
    if (rc) {
        reb_prewhiten_destroy(p);
        return rc;
    }
    *out = p;
    return REB_OK;
}

void reb_prewhiten_destroy(reb_prewhiten *p)
{
    if (!p) return;
    reb__rfft_destroy(p->t);
    reb__rfft_buf_free(p->buf);
    free(p);
}

size_t reb_prewhiten_n(const reb_prewhiten *p) { return p->n; }

int reb__prewhiten_buf(reb__rfft *t, double *buf, unsigned threads)
{
    const size_t n = reb__rfft_n(t);
    reb__rfft_forward(t, buf, threads);
    const size_t m = reb__rfft_unit(t, buf);
    if (m == 0) return reb__error(REB_ENODATA, "pre-whitening: the record is constant (only DC to whiten)");
    reb__rfft_inverse(t, buf, threads);
    const double g = 1.0 / sqrt((double)m);
    for (size_t i = 0; i < n; i++) buf[i] *= g;
    return REB_OK;
}

int reb_prewhiten_execute(reb_prewhiten *p, const double *x, double *y)
{
    assert(p && x && y);
    int rc = reb__check_finite(x, p->n, "pre-whitening input");
    if (rc) return rc;
    memcpy(p->buf, x, p->n * sizeof *x);
    if ((rc = reb__prewhiten_buf(p->t, p->buf, 1))) return rc;
    memcpy(y, p->buf, p->n * sizeof *y);
    return REB_OK;
}
