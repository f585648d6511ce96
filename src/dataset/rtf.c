/* Dataset: run to failure - one long streamed signal whose fault severity grows by a law, with
 * labels over time windows (remaining useful life).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <errno.h>
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "core/error_internal.h"
#include "dataset/dataset_internal.h"
#include "dataset/generate_internal.h"
#include "dataset/h5_internal.h"
#include "io/io_internal.h"
#include "rebsim/error.h"
#include "rebsim/io.h"
#include "rebsim/synth.h"

#define RTF_CHUNK ((hsize_t)1 << 18)
#define REF_S 2.0 /* noise reference: the first REF_S seconds of the severity-1 clean signal */

double reb_dataset_rtf_severity(const reb_dataset_spec *spec, double t_s)
{
    const reb__rtf *r = &spec->rtf;
    if (!spec->is_rtf || t_s < r->onset_s) return 0.0;
    double u = (t_s - r->onset_s) / (r->duration_s - r->onset_s);
    if (u > 1) u = 1;
    switch (r->law) {
    case REB__LAW_LINEAR: return r->severity_start + (r->severity_end - r->severity_start) * u;
    case REB__LAW_EXPONENTIAL: return r->severity_start * pow(r->severity_end / r->severity_start, u);
    case REB__LAW_STEP: {
        double level = r->severity_start;
        for (size_t k = 0; k < r->n_steps && r->step_t_s[k] <= t_s; k++) level = r->step_level[k];
        return level;
    }
    }
    return 0.0;
}

typedef struct {
    uint64_t index;
    double t_start_s, t_end_s, severity, rul_s, rms;
    uint64_t n_impacts;
} window_row;

static hid_t window_type(void)
{
    hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(window_row));
    H5Tinsert(t, "index", HOFFSET(window_row, index), H5T_NATIVE_UINT64);
    H5Tinsert(t, "t_start_s", HOFFSET(window_row, t_start_s), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "t_end_s", HOFFSET(window_row, t_end_s), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "severity", HOFFSET(window_row, severity), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "rul_s", HOFFSET(window_row, rul_s), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "rms", HOFFSET(window_row, rms), H5T_NATIVE_DOUBLE);
    H5Tinsert(t, "n_impacts", HOFFSET(window_row, n_impacts), H5T_NATIVE_UINT64);
    return t;
}

static hid_t extendable(hid_t f, const char *name, hid_t type, hsize_t chunk)
{
    hsize_t dims[1] = {0};
    return reb__ds_make_dataset(f, name, type, 1, dims, &chunk, 1);
}

/* Append n records of mem type to a 1D extendable dataset holding *len records. */
static int append(hid_t d, hid_t mtype, const void *data, hsize_t n, hsize_t *len)
{
    if (n == 0) return 0;
    hsize_t nl = *len + n;
    if (H5Dset_extent(d, &nl) < 0) return -1;
    hid_t fsp = H5Dget_space(d);
    hid_t msp = H5Screate_simple(1, &n, NULL);
    herr_t e = H5Sselect_hyperslab(fsp, H5S_SELECT_SET, len, NULL, &n, NULL);
    if (e >= 0) e = H5Dwrite(d, mtype, msp, fsp, H5P_DEFAULT, data);
    H5Sclose(msp);
    H5Sclose(fsp);
    if (e < 0) return -1;
    *len = nl;
    return 0;
}

/* P1 of the noise law: mean square of the severity-1 clean signal over its first REF_S s. */
static int reference_power(reb_ds_generator *g, const reb_ds_params *p, double *p1)
{
    reb_ds_params q = *p;
    q.duration_s = p->duration_s < REF_S ? p->duration_s : REF_S;
    q.n_samples = (size_t)round(q.duration_s * q.fs_hz);
    reb_synth *s = NULL;
    int rc = reb__ds_synth_for(g, &q, &s);
    if (rc) return rc;
    double *x = reb__malloc_array(q.n_samples, sizeof(double));
    reb_impact *imp = reb__malloc_array(q.n_samples, sizeof(reb_impact));
    size_t ni;
    rc = (!x || !imp) ? REB_ENOMEM : reb_synth_run(s, x, NULL, NULL, imp, q.n_samples, &ni);
    double acc = 0;
    for (size_t k = 0; !rc && k < q.n_samples; k++) acc += x[k] * x[k];
    *p1 = acc / (double)q.n_samples;
    free(x);
    free(imp);
    reb_synth_destroy(s);
    return rc;
}

static int rtf_stream(const reb_dataset_spec *spec, const char *out_dir, reb_ds_progress_fn progress, void *user,
                      reb_cancel_fn cancel, void *cancel_user);

int reb_dataset_rtf_run(const reb_dataset_spec *spec, const char *out_dir, reb_ds_progress_fn progress,
                        void *user, reb_cancel_fn cancel, void *cancel_user)
{
    if (!spec->is_rtf) return reb__error(REB_EINVAL, "not a run-to-failure spec");
    int prc = reb__ds_precheck(spec);
    if (prc) return prc;
    if (mkdir(out_dir, 0777) != 0 && errno != EEXIST)
        return reb__error(REB_EIO, "cannot create folder '%s': %s", out_dir, strerror(errno));
    int lock_fd = -1;
    if ((prc = reb__ds_lock(out_dir, 1, &lock_fd)) != REB_OK) return prc;
    prc = rtf_stream(spec, out_dir, progress, user, cancel, cancel_user);
    reb__dir_unlock(lock_fd);
    return prc;
}

/* The run itself, in the locked folder. */
static int rtf_stream(const reb_dataset_spec *spec, const char *out_dir, reb_ds_progress_fn progress, void *user,
                      reb_cancel_fn cancel, void *cancel_user)
{
    const reb__rtf *r = &spec->rtf;
    reb_ds_params p;
    int rc = reb_dataset_example_params(spec, 0, &p);
    if (rc) return rc;
    size_t N = p.n_samples;
    size_t blk = (size_t)ceil(r->block_s * p.fs_hz);
    size_t wlen = (size_t)round(r->window_s * p.fs_hz);
    if (blk < 1) blk = 1;
    if (wlen < 1) wlen = 1;
    size_t n_win = (N + wlen - 1) / wlen;

    reb_ds_generator *g = NULL;
    reb_synth *s = NULL;
    double *x = NULL;
    float *xf = NULL;
    reb_impact *imp = NULL;
    reb__ds_impact_row *ir = NULL;
    window_row *win = NULL;
    gsl_rng *noise = NULL;
    hid_t f = -1, dsig = -1, dimp = -1, it = -1;
    char tmp[4096] = "", csv[4096];
    double p1 = 0;
    if ((rc = reb_ds_generator_create(&g, spec))) goto done;
    if ((rc = reference_power(g, &p, &p1))) goto done;
    if ((rc = reb__ds_synth_for(g, &p, &s))) goto done;
    x = reb__malloc_array(blk, sizeof *x);
    xf = reb__malloc_array(blk, sizeof *xf);
    imp = reb__malloc_array(blk, sizeof *imp);
    ir = reb__malloc_array(blk, sizeof *ir);
    win = reb__calloc_array(n_win, sizeof *win);
    noise = gsl_rng_alloc(gsl_rng_mt19937);
    if (!x || !xf || !imp || !ir || !win || !noise) {
        rc = reb__error(REB_ENOMEM, "out of memory");
        goto done;
    }
    gsl_rng_set(noise, (unsigned long)(reb_splitmix64(p.seed ^ 2u) & 0xffffffffu));
    reb__ds_background bg;
    if ((rc = reb__ds_background_get(g, &p, &bg))) goto done;
    double sigma = isfinite(p.snr_db) ? sqrt(p1 / pow(10.0, p.snr_db / 10.0)) : 0.0;

    reb__ds_tmp_name(tmp, sizeof tmp, out_dir, "run.h5");
    f = reb__ds_h5_create(tmp);
    it = reb__ds_impact_type();
    if (f >= 0) {
        dsig = extendable(f, "signal", H5T_IEEE_F32LE, RTF_CHUNK);
        dimp = extendable(f, "impacts", it, 4096);
    }
    if (f < 0 || dsig < 0 || dimp < 0) {
        rc = reb__error(REB_EIO, "HDF5: cannot create '%s'", tmp);
        goto done;
    }
    hsize_t len_sig = 0, len_imp = 0;
    size_t pos = 0;
    while (pos < N) {
        size_t got = 0, got_imp = 0;
        if (cancel && cancel(cancel_user)) {
            rc = reb__error(REB_ECANCELED, "cancelled at %.3f of %.3f s (a run to failure is not resumable: start "
                            "it again)", (double)pos / p.fs_hz, (double)N / p.fs_hz);
            goto done;
        }
        if ((rc = reb_synth_next(s, x, NULL, NULL, blk, imp, blk, &got, &got_imp))) goto done;
        if (got == 0) break;
        for (size_t k = 0; k < got; k++) {
            size_t i = pos + k;
            double sev = reb_dataset_rtf_severity(spec, (double)i / p.fs_hz);
            double v = sev * x[k] + reb__ds_background_at(&bg, i);
            if (sigma > 0) v += gsl_ran_gaussian_ziggurat(noise, sigma);
            xf[k] = (float)v;
            win[i / wlen].rms += v * v;
        }
        for (size_t k = 0; k < got_imp; k++) {
            ir[k].example = 0;
            ir[k].index = imp[k].index;
            ir[k].t_s = imp[k].t_s;
            ir[k].start = imp[k].start;
            ir[k].period_s = imp[k].period_s;
            ir[k].shaft_hz = imp[k].shaft_hz;
            ir[k].amplitude = imp[k].amplitude * reb_dataset_rtf_severity(spec, imp[k].t_s);
            size_t w = imp[k].start / wlen;
            if (w < n_win && ir[k].amplitude > 0) win[w].n_impacts++; /* only impacts that show */
        }
        if (append(dsig, H5T_NATIVE_FLOAT, xf, got, &len_sig) || append(dimp, it, ir, got_imp, &len_imp)) {
            rc = reb__error(REB_EIO, "HDF5: cannot append to '%s'", tmp);
            goto done;
        }
        pos += got;
        if (progress) progress(user, pos, N);
    }
    if (pos != N) {
        rc = reb__error(REB_EINTERNAL, "generator gave %zu of %zu samples", pos, N);
        goto done;
    }
    size_t cap = 256 + n_win * 160;
    char *text = malloc(cap);
    if (!text) {
        rc = reb__error(REB_ENOMEM, "out of memory");
        goto done;
    }
    size_t o = (size_t)snprintf(text, cap, "index,t_start_s,t_end_s,severity,rul_s,rms,n_impacts\n");
    for (size_t w = 0; w < n_win; w++) {
        size_t a = w * wlen, b = a + wlen < N ? a + wlen : N;
        window_row *wr = &win[w];
        wr->index = w;
        wr->t_start_s = (double)a / p.fs_hz;
        wr->t_end_s = (double)b / p.fs_hz;
        wr->severity = reb_dataset_rtf_severity(spec, 0.5 * (wr->t_start_s + wr->t_end_s));
        wr->rul_s = r->failure_s - wr->t_end_s;
        wr->rms = sqrt(wr->rms / (double)(b - a));
        char v[5][REB_FORMAT_DOUBLE_MAX]; /* shortest round-trip text (io.h) */
        reb_format_double(wr->t_start_s, v[0]);
        reb_format_double(wr->t_end_s, v[1]);
        reb_format_double(wr->severity, v[2]);
        reb_format_double(wr->rul_s, v[3]);
        reb_format_double(wr->rms, v[4]);
        o += (size_t)snprintf(text + o, cap - o, "%zu,%s,%s,%s,%s,%s,%llu\n", w, v[0], v[1], v[2], v[3], v[4],
                              (unsigned long long)wr->n_impacts);
    }
    hid_t wt = window_type();
    hsize_t wn = n_win;
    hid_t wsp = H5Screate_simple(1, &wn, NULL);
    hid_t dw = H5Dcreate2(f, "windows", wt, wsp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    int bad = dw < 0 || H5Dwrite(dw, wt, H5S_ALL, H5S_ALL, H5P_DEFAULT, win) < 0;
    if (dw >= 0) H5Dclose(dw);
    H5Sclose(wsp);
    H5Tclose(wt);
    hid_t asp = H5Screate(H5S_SCALAR);
    hid_t st = H5Tcopy(H5T_C_S1);
    H5Tset_size(st, strlen(spec->canonical) + 1);
    hid_t a = H5Acreate2(f, "spec", st, asp, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0 || H5Awrite(a, st, spec->canonical) < 0) bad = 1;
    if (a >= 0) H5Aclose(a);
    double fs = p.fs_hz;
    a = H5Acreate2(f, "fs_hz", H5T_IEEE_F64LE, asp, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0 || H5Awrite(a, H5T_NATIVE_DOUBLE, &fs) < 0) bad = 1;
    if (a >= 0) H5Aclose(a);
    H5Tclose(st);
    H5Sclose(asp);
    if (bad) {
        free(text);
        rc = reb__error(REB_EIO, "HDF5: cannot write the windows of '%s'", tmp);
        goto done;
    }
    H5Dclose(dsig);
    H5Dclose(dimp);
    dsig = dimp = -1;
    herr_t ce = H5Fclose(f);
    f = -1;
    if (ce < 0) rc = reb__error(REB_EIO, "HDF5: cannot close '%s'", tmp);
    if (!rc) rc = reb__ds_publish(tmp, out_dir, "run.h5");
    /* SHA256SUMS (run.h5, windows.csv from its text) before windows.csv, which marks completion */
    reb__ds_sum sums[2];
    if (!rc) rc = reb__ds_sum_file(out_dir, "run.h5", &sums[0]);
    if (!rc) {
        snprintf(sums[1].name, sizeof sums[1].name, "windows.csv");
        reb_sha256(text, o, sums[1].hex);
        rc = reb__ds_write_sums(out_dir, sums, 2);
    }
    if (!rc) {
        snprintf(csv, sizeof csv, "%s/windows.csv", out_dir);
        rc = reb_file_write_atomic(csv, text, o);
    }
    free(text);
    tmp[0] = '\0';
done:
    if (dsig >= 0) H5Dclose(dsig);
    if (dimp >= 0) H5Dclose(dimp);
    if (it >= 0) H5Tclose(it);
    if (f >= 0) {
        H5Fclose(f);
    }
    if (rc && tmp[0]) unlink(tmp);
    if (noise) gsl_rng_free(noise);
    free(x);
    free(xf);
    free(imp);
    free(ir);
    free(win);
    reb_synth_destroy(s);
    reb_ds_generator_destroy(g);
    return rc;
}
