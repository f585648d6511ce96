/* rebsim: result files of named arrays with units and axes (HDF5, MATLAB, NumPy, CSV).
 *
 * A result file set holds tables: a table is n rows of one or more named double columns with a
 * unit each, and an optional axis (frequency, time, order, angle) that is either explicit (an
 * array) or uniform (start + i * step). Tables live in groups ("marker_sets/shaft"); groups carry
 * attributes (numbers and strings: the summary numbers). The files are written inside an output
 * set (io.h) and appear only when the set is committed, together with its other files, or not at
 * all. Layouts and loading recipes (h5py, numpy, scipy, MATLAB): docs/io.md, "Result files".
 *
 * Memory: a table is written when it is added, straight from the caller's arrays (no copy of an
 * array is kept or made, except 16 KiB of CSV text at a time); only the names, and the attributes
 * until close, are kept. A MAT file that must turn into v7.3 (below) reads its earlier tables
 * back one at a time.
 *
 * Not thread-safe: the HDF5 library is the serial build and libmatio writes v7.3 files through it,
 * so call every reb_results_* function from one thread, and not while another thread of the
 * process uses HDF5 (reb_dataset_run's writer). HDF5's automatic error printing is switched off
 * during each call and restored after it; HDF5's and libmatio's messages end up in
 * reb_last_error(). The library never prints.
 *
 * Copyright (C) 2026 the rebsim authors. SPDX-License-Identifier: GPL-3.0-or-later
 */
#ifndef REBSIM_RESULTS_H
#define REBSIM_RESULTS_H

#include <stddef.h>

#include "rebsim/error.h"
#include "rebsim/io.h" /* reb_outset */

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { REB_RESULTS_H5 = 0, REB_RESULTS_MAT, REB_RESULTS_NPY, REB_RESULTS_CSV } reb_results_format;

/* "h5" (also "hdf5"), "mat", "npy", "csv", case-insensitive. REB_OK or REB_EINVAL (lists the names). */
int reb_results_format_parse(const char *name, reb_results_format *f);
/* "h5", "mat", "npy", "csv" (NULL for a value outside the enum). */
const char *reb_results_format_name(reb_results_format f);

/* A name (table, column, axis, group component, attribute key): a letter, then letters, digits or
 * '_', at most 63 characters (a MATLAB identifier, a Python identifier, a plain file name). */

typedef struct {
    const char *name; /* column name, e.g. "amplitude" (a name as above) */
    const char *unit; /* e.g. "g", "Hz", "rev", "1" (dimensionless); never NULL */
    const double *x;  /* n values, caller-owned, only read during reb_results_add_table; may be NULL
                         when n == 0 */
} reb_results_column;

typedef struct {
    const char *group;       /* NULL or "" = top level, else a '/'-separated path of names:
                                "marker_sets/shaft" (at most 900 characters) */
    const char *name;        /* table name: "spectrum", "envelope", "order_spectrum", ... */
    const char *description; /* one line (no control characters), may be NULL */
    size_t n;                /* rows, may be 0 */
    const char *axis_name;   /* first CSV column: "f_hz", "t_s", "order", "angle_rev"; NULL = no axis */
    const char *axis_unit;   /* "Hz", "s", "order", "rev"; required with axis_name */
    const double *axis;      /* explicit axis values [n], or NULL = uniform axis_start + i * axis_step
                                (both finite) */
    double axis_start, axis_step;
    size_t n_columns; /* >= 1; column names distinct and not axis_name */
    const reb_results_column *columns;
} reb_results_table;

typedef struct reb_results reb_results;

/* Result files inside the output set `set` (io.h): they are written to temporaries now and
 * published by reb_outset_commit(set) together with the set's other files (all or nothing).
 * stem: a plain name (letters, digits, '_', '-', '.', not starting with '.', at most 100), used
 * for the file names below.
 *   H5:  one file <stem>.h5 (HDF5, no timestamps: the same tables give the same bytes); a group per
 *        table (nested groups for group paths) holding one float64 dataset [n] per column with the
 *        attribute "unit"; group attributes "columns" (the column names in order), "description"
 *        (when given), "axis_name" and "axis_unit" (with an axis), and either the axis as a dataset
 *        named axis_name (attribute "unit") when explicit, or "axis_start", "axis_step" (float64)
 *        when uniform; attributes via reb_results_attr_* on groups (path "" = root). Strings are
 *        variable-length UTF-8 (h5py reads them as str).
 *   MAT: one MAT file <stem>.mat (libmatio, level 5, uncompressed); a 1x1 struct variable per table,
 *        named by the flat name (below), fields = the columns (n x 1 double), the axis (explicit,
 *        field axis_name) or <axis_name>_start / <axis_name>_step (uniform, scalars), units as a
 *        nested struct `units` (a char field per column and for the axis), `description` (char)
 *        when given; attributes gathered into a struct variable `summary` written at close (nested
 *        structs by path). Loads in MATLAB (load) and scipy.io.loadmat. A table whose variable
 *        would exceed 2^31 - 1 bytes (MATLAB's level-5 limit: about 268 million doubles in all its
 *        columns) turns the file into MAT v7.3 (HDF5-based; libmatio of Debian has it): the tables
 *        written so far are copied into a new v7.3 file one at a time, and the rest go there too.
 *        MATLAB loads v7.3, scipy.io.loadmat does not (read it with h5py). Without v7.3 support in
 *        libmatio such a table is REB_ERANGE. Flat names and field names must be at most 63
 *        characters; a flat name "summary" and columns "units" or "description" are refused.
 *   NPY: one .npy file (float64 '<f8', 1-D (n,), version 1.0 header) per column: <flat>.npy when
 *        the table has one column, else <flat>_<column>.npy; an explicit axis <flat>_<axis_name>.npy;
 *        plus <stem>_index.json (written at close) listing every table with group, name,
 *        description, rows, axis (unit, and file or start/step) and columns (unit, file), and the
 *        attributes (nested objects by path; a non-finite number is null).
 *   CSV: one file <flat>.csv per table: header "axis_name,col1,col2..." (no axis column when
 *        axis_name is NULL), one line per row, values by reb_format_double (the shortest text that
 *        reads back to the same double, io.h), i.e. today's `rebsim analyze` CSV files.
 * The flat name of a table is name, or name + "_" + the last component of group when group is set
 * ("order_spectrum" in "marker_sets/shaft" -> "order_spectrum_shaft"): today's CSV names. In
 * MAT, NPY and CSV two tables with one flat name are refused (REB_EINVAL); in H5 only the same
 * (group, name) is.
 * Returns REB_OK, REB_EINVAL (stem not a plain name; its file already in the set), REB_EIO
 * (temporary cannot be created: folder and system error), REB_ENOMEM, REB_EINTERNAL (HDF5 or
 * libmatio cannot start the file; their message is given). */
int reb_results_create(reb_results **out, reb_outset *set, reb_results_format f, const char *stem);

/* Optional, before the tables: the caller expects columns of about column_bytes each (n x 8 for
 * n rows). H5: from 1 MiB on, the thread that writes large datasets starts now and makes its
 * 24 MiB buffer while the caller computes, instead of in the first large table's call (where
 * faulting in fresh memory costs the caller's thread: some 20-30 ms on the project's VM). Other
 * formats, and small columns, ignore it. Returns REB_OK, or the error of a failed or closed object. */
int reb_results_expect(reb_results *r, size_t column_bytes);

/* Write one table now (the caller may free its arrays on return: memory stays bounded by the
 * caller's own arrays; no copy of the data is kept). A duplicate (group, name) is REB_EINVAL; a
 * non-finite value is not refused: it is written as it is (NaN/Inf in HDF5/MAT/NPY, "nan", "inf",
 * "-inf" in CSV).
 * Returns REB_OK; REB_EINVAL (a bad name, unit or description, NULL array with n > 0, non-finite
 * uniform axis, duplicate table or file name, after close: nothing was written and the object
 * stays usable); REB_EIO (disk full, folder gone...), REB_ERANGE (MAT: the 2^31-byte limit without
 * v7.3 support), REB_ENOMEM, REB_EINTERNAL (HDF5/libmatio failed): after these the object is
 * failed, every later call returns the same error, and the set must not be committed (its commit
 * would fail: the file is never marked complete). */
int reb_results_add_table(reb_results *r, const reb_results_table *t);

/* Attributes of a group (path "" or NULL = root, else names separated by '/'; the group is created
 * if missing); setting a key again replaces its value. A key may not also be a group path
 * component at the same level (the MAT struct and the JSON object could not hold both): REB_EINVAL.
 * H5: HDF5 attributes (float64 scalar, or variable-length UTF-8 string); MAT: fields of the
 * `summary` struct (nested by path); NPY: "attributes" of <stem>_index.json; CSV: checked, not
 * written (summary.json holds the numbers). v: any double (non-finite: NaN/Inf in H5 and MAT,
 * null in JSON); a string with no control characters.
 * Returns REB_OK, REB_EINVAL, REB_ENOMEM, REB_EINTERNAL (HDF5 failed, e.g. path names a column's
 * dataset: the object stays usable), or the error of a failed object. */
int reb_results_attr_number(reb_results *r, const char *path, const char *key, double v);
int reb_results_attr_string(reb_results *r, const char *path, const char *key, const char *v);

/* Finish the file(s) into their temporaries (close HDF5/MAT files, write the summary and the
 * index) and mark them complete in the set. Must be called before reb_outset_commit; a second call
 * is REB_EINVAL. Returns the codes of add_table. */
int reb_results_close(reb_results *r);

/* The names of the files this object has put into the set so far (after close: all of them), in
 * the order created, as one string with a '\n' after each name; owned by r, valid until the next
 * call on r. For messages and listings ("wrote results.h5"). */
const char *reb_results_files(reb_results *r);

/* Free; files not closed are abandoned (the set removes the temporaries). Accepts NULL. */
void reb_results_destroy(reb_results *r);

#ifdef __cplusplus
}
#endif
#endif
