/* Private HDF5 helpers (h5_util.h).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#include <stdio.h>
#include <string.h>

#include "core/h5_util.h"

static _Thread_local char reb__h5_kept[400];

void reb__h5_quiet_begin(reb__h5_quiet *q)
{
    reb__h5_kept[0] = '\0';
    q->func = NULL;
    q->data = NULL;
    H5Eget_auto2(H5E_DEFAULT, &q->func, &q->data);
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

void reb__h5_quiet_end(const reb__h5_quiet *q)
{
    H5Eset_auto2(H5E_DEFAULT, q->func, q->data);
}

typedef struct {
    char *buf;
    size_t len;
} reb__h5_walk;

static herr_t reb__h5_walk_cb(unsigned n, const H5E_error2_t *e, void *client)
{
    reb__h5_walk *w = client;
    if (n == 0 && e->desc) { /* the innermost: where the failure was found */
        /* the file drivers' messages carry a time, pointers and sizes: keep what they say and errno's text */
        const char *sys = strstr(e->desc, "error message = '"), *colon = strchr(e->desc, ':');
        if (sys && colon && colon < sys) {
            sys += strlen("error message = '");
            const char *end = strchr(sys, '\'');
            snprintf(w->buf, w->len, ": HDF5: %.*s: %.*s", (int)(colon - e->desc), e->desc,
                     (int)(end ? end - sys : (long)strlen(sys)), sys);
        } else
            snprintf(w->buf, w->len, ": HDF5 %s: %s", e->func_name ? e->func_name : "", e->desc);
        for (char *p = w->buf; *p; p++)
            if (*p == '\n' || *p == '\r' || *p == '\t') *p = ' ';
    }
    return 0;
}

static void reb__h5_innermost(char *buf, size_t len)
{
    reb__h5_walk w = {buf, len};
    buf[0] = '\0';
    /* upward: n == 0 is the innermost frame, where the failure was found */
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, reb__h5_walk_cb, &w);
}

int reb__h5_bad(int failed)
{
    if (failed && !reb__h5_kept[0]) reb__h5_innermost(reb__h5_kept, sizeof reb__h5_kept);
    return failed;
}

const char *reb__h5_message(char *buf, size_t len)
{
    if (reb__h5_kept[0])
        snprintf(buf, len, "%s", reb__h5_kept);
    else
        reb__h5_innermost(buf, len);
    reb__h5_kept[0] = '\0';
    H5Eclear2(H5E_DEFAULT);
    return buf;
}

hid_t reb__h5_plist_no_times(hid_t cls)
{
    hid_t p = H5Pcreate(cls);
    if (reb__h5_bad(p < 0)) return H5I_INVALID_HID;
    if (reb__h5_bad(H5Pset_obj_track_times(p, 0) < 0)) {
        H5Pclose(p);
        return H5I_INVALID_HID;
    }
    return p;
}

/* Create (replacing) attribute key of type t and space s on obj and write buf. */
static int reb__h5_attr_write(hid_t obj, const char *key, hid_t t, hid_t s, hid_t mem_t, const void *buf)
{
    int rc = -1;
    if (s < 0 || t < 0) goto done;
    htri_t ex = H5Aexists(obj, key);
    if (reb__h5_bad(ex < 0 || (ex > 0 && H5Adelete(obj, key) < 0))) goto done;
    hid_t a = H5Acreate2(obj, key, t, s, H5P_DEFAULT, H5P_DEFAULT);
    if (reb__h5_bad(a < 0)) goto done;
    rc = reb__h5_bad(H5Awrite(a, mem_t, buf) < 0) ? -1 : 0;
    if (reb__h5_bad(H5Aclose(a) < 0)) rc = -1;
done:
    return rc;
}

int reb__h5_attr_double(hid_t obj, const char *key, double v)
{
    hid_t s = H5Screate(H5S_SCALAR);
    int rc = reb__h5_attr_write(obj, key, H5T_IEEE_F64LE, s, H5T_NATIVE_DOUBLE, &v);
    if (s >= 0) H5Sclose(s);
    return rc;
}

static hid_t reb__h5_vlstr(void)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    if (reb__h5_bad(t < 0)) return t;
    if (reb__h5_bad(H5Tset_size(t, H5T_VARIABLE) < 0 || H5Tset_cset(t, H5T_CSET_UTF8) < 0)) {
        H5Tclose(t);
        return H5I_INVALID_HID;
    }
    return t;
}

int reb__h5_attr_string(hid_t obj, const char *key, const char *v)
{
    hid_t t = reb__h5_vlstr(), s = H5Screate(H5S_SCALAR);
    int rc = reb__h5_attr_write(obj, key, t, s, t, &v);
    if (s >= 0) H5Sclose(s);
    if (t >= 0) H5Tclose(t);
    return rc;
}

int reb__h5_attr_strings(hid_t obj, const char *key, const char *const *v, size_t n)
{
    hsize_t dim = (hsize_t)n;
    hid_t t = reb__h5_vlstr(), s = H5Screate_simple(1, &dim, NULL);
    int rc = reb__h5_attr_write(obj, key, t, s, t, v);
    if (s >= 0) H5Sclose(s);
    if (t >= 0) H5Tclose(t);
    return rc;
}
