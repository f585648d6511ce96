/* Private HDF5 helpers shared by the modules that write HDF5 files (io/results, dataset/). Not
 * installed. Every function is called from one thread (HDF5 is the serial build).
 * SPDX-License-Identifier: GPL-3.0-or-later */
#ifndef REB_CORE_H5_UTIL_H
#define REB_CORE_H5_UTIL_H

#include <hdf5.h>
#include <stddef.h>

/* HDF5's automatic error printing switched off for the default error stack, and back to what it
 * was (so a program that wants HDF5's printing keeps it outside rebsim's calls). */
typedef struct {
    H5E_auto2_t func;
    void *data;
} reb__h5_quiet;
void reb__h5_quiet_begin(reb__h5_quiet *q);
void reb__h5_quiet_end(const reb__h5_quiet *q);

/* Keep the innermost message of HDF5's error stack now (the next HDF5 call clears the stack), unless
 * one is kept already; returns failed, so that a call site reads `if (reb__h5_bad(x < 0)) ...`. */
int reb__h5_bad(int failed);
/* ": HDF5 <function>: <message>" on one line into buf: the message kept by reb__h5_bad, else the
 * innermost of the current stack ("" when there is none); then both are cleared. Returns buf. */
const char *reb__h5_message(char *buf, size_t len);

/* A property list for files, groups and datasets that records no timestamps (byte-reproducible
 * files): H5P_FILE_CREATE, H5P_GROUP_CREATE or H5P_DATASET_CREATE. H5I_INVALID_HID on failure. */
hid_t reb__h5_plist_no_times(hid_t cls);

/* Scalar attributes on an object (replaced when present): float64, variable-length UTF-8 string,
 * and a 1-D array of n strings. Return 0 or -1 (HDF5's error stack holds why). */
int reb__h5_attr_double(hid_t obj, const char *key, double v);
int reb__h5_attr_string(hid_t obj, const char *key, const char *v);
int reb__h5_attr_strings(hid_t obj, const char *key, const char *const *v, size_t n);

#endif
