/* Sample-rate conversion with libsamplerate (SRC_SINC_BEST_QUALITY), streamed in blocks so that only
 * a small float buffer is needed next to the double arrays.
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <assert.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <samplerate.h>

#include "core/bigmem.h"
#include "core/error_internal.h"
#include "io/io_internal.h"

#define REB__SRC_BLOCK 4096

int reb_resample(const double *x, size_t n, double fs_in_hz, double fs_out_hz, double **y, size_t *ny)
{
    assert(x && y && ny);
    *y = NULL;
    *ny = 0;
    if (!(fs_in_hz > 0) || !isfinite(fs_in_hz) || !(fs_out_hz > 0) || !isfinite(fs_out_hz))
        return reb__error(REB_EINVAL, "resampling %g Hz -> %g Hz: rates must be finite and > 0", fs_in_hz,
                          fs_out_hz);
    if (n == 0) return reb__error(REB_EINVAL, "resampling: no samples");
    /* libsamplerate computes in float: values beyond FLT_MAX (1e39 in a raw float64 pulse) came
     * back as inf/NaN, tiny ones as float subnormals. The input is scaled by a power of two that
     * brings its peak into [0.5, 1) and the output scaled back: exact in both directions, so a
     * signal that fitted float anyway gives the very same bits. */
    double peak = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i])) return reb__error(REB_EINVAL, "resampling: sample %zu is not finite (%g)", i, x[i]);
        peak = fmax(peak, fabs(x[i]));
    }
    int e2 = 0;
    if (peak > 0.0) (void)frexp(peak, &e2); /* ldexp by e2, not a factor 2^e2: that overflows at 1e308 */
    const double ratio = fs_out_hz / fs_in_hz;
    if (!src_is_valid_ratio(ratio) || ratio < 1.0 / 256 || ratio > 256)
        return reb__error(REB_EINVAL, "resampling %g Hz -> %g Hz: ratio %g outside [1/256, 256]", fs_in_hz,
                          fs_out_hz, ratio);
    const double target_d = floor((double)n * ratio + 0.5);
    if (target_d < 1) return reb__error(REB_EINVAL, "resampling %zu samples by %g leaves none", n, ratio);
    if (target_d > (double)(SIZE_MAX / sizeof(double)))
        return reb__error(REB_ENOMEM, "resampling %zu samples by %g: output too large", n, ratio);
    const size_t target = (size_t)target_d;
    double *out = reb__big_malloc_array(target, sizeof *out);
    if (!out) return REB_ENOMEM;
    if (fs_in_hz == fs_out_hz) {
        memcpy(out, x, n * sizeof *x);
        *y = out;
        *ny = n;
        return REB_OK;
    }
    /* output block large enough for one input block at this ratio, plus the filter's tail */
    const size_t out_block = (size_t)ceil(REB__SRC_BLOCK * ratio) + 64;
    float *fin = reb__malloc_array(REB__SRC_BLOCK, sizeof *fin);
    float *fout = reb__malloc_array(out_block, sizeof *fout);
    int err = 0, rc = REB_OK;
    SRC_STATE *st = src_new(SRC_SINC_BEST_QUALITY, 1, &err);
    if (!fin || !fout) {
        rc = REB_ENOMEM;
        goto done;
    }
    if (!st) {
        rc = reb__error(REB_EINTERNAL, "libsamplerate: %s", src_strerror(err));
        goto done;
    }
    size_t pos = 0, got = 0;
    SRC_DATA d;
    memset(&d, 0, sizeof d);
    d.src_ratio = ratio;
    d.data_out = fout;
    d.output_frames = (long)out_block;
    /* Feed blocks; once all input is given keep calling with end_of_input until no output remains. */
    for (;;) {
        size_t k = n - pos < REB__SRC_BLOCK ? n - pos : REB__SRC_BLOCK;
        for (size_t i = 0; i < k; i++)
            fin[i] = (float)ldexp(x[pos + i], -e2);
        d.data_in = fin;
        d.input_frames = (long)k;
        d.end_of_input = pos + k == n;
        err = src_process(st, &d);
        if (err) {
            rc = reb__error(REB_EINTERNAL, "libsamplerate: %s", src_strerror(err));
            goto done;
        }
        for (long i = 0; i < d.output_frames_gen && got < target; i++) {
            out[got] = ldexp((double)fout[i], e2);
            if (!isfinite(out[got])) {
                rc = reb__error(REB_ERANGE, "resampling: output sample %zu exceeds the range of a double (the "
                                "filter's overshoot on samples near %g)", got, peak);
                goto done;
            }
            got++;
        }
        pos += (size_t)d.input_frames_used;
        if (d.end_of_input && d.input_frames_used == (long)k && d.output_frames_gen == 0) break;
        if (got == target) break;
    }
    /* libsamplerate may stop one sample short of round(n * ratio) (checked for ratios 1/333 to 233
     * and n = 1 to 1e5): hold the last value for it */
    for (; got < target; got++)
        out[got] = got ? out[got - 1] : 0.0;
    *y = out;
    *ny = target;
    out = NULL;
done:
    if (st) src_delete(st);
    free(fin);
    free(fout);
    free(out);
    return rc;
}
