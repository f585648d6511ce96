# SPDX-License-Identifier: GPL-3.0-or-later
"""Oracle of cli_analyze: the same `rebsim analyze` run written as CSV, HDF5, MAT and NPY gives the
same tables. Every CSV value is the shortest text that reads back to its double, so the CSV files
are the reference, read with the csv module; results.h5 is read with python3-h5py, results.mat
with scipy.io.loadmat, the .npy files with numpy.load (Debian packages, /usr/bin/python3). Every
column must be equal bit for bit, the axes too (uniform ones as start + i step), the units as the
pipeline states them, and the summary numbers of summary.json must be attributes of results.h5
and fields of the MAT `summary` struct.
usage: analyze_formats.py CSV_DIR H5_DIR MAT_DIR NPY_DIR. Exit 0 passed, 1 failed, 77 skipped."""
import csv
import json
import math
import os
import sys

try:
    import h5py
    import numpy as np
    import scipy.io
except ImportError as e:  # pragma: no cover
    from oracle_skip import missing

    missing("%s (Debian python3-h5py, python3-numpy, python3-scipy)" % e)

CSV, H5, MAT, NPY = sys.argv[1:5]
fails = []
UNITS = {"f_hz": "Hz", "t_s": "s", "order": "order", "angle_rev": "rev"}


def fail(msg):
    fails.append(msg)


def same(what, got, want):
    got = np.ascontiguousarray(np.asarray(got, dtype="<f8").reshape(-1))
    if got.shape != want.shape or got.tobytes() != want.tobytes():
        fail("%s: %d values differ from the CSV (%d)" % (what, got.size, want.size))


# the CSV tables: flat name -> (header, columns as float64 arrays)
tables = {}
for fn in sorted(os.listdir(CSV)):
    if not fn.endswith(".csv"):
        continue
    rows = list(csv.reader(open(os.path.join(CSV, fn))))
    head = rows[0]
    cols = np.array([[float(v) for v in r] for r in rows[1:]], dtype="<f8").reshape(len(rows) - 1, len(head))
    tables[fn[:-4]] = (head, cols)
if len(tables) < 10:
    fail("only %d CSV tables" % len(tables))

# HDF5: every group with a "columns" attribute is a table; its flat name as in results.h
f = h5py.File(os.path.join(H5, "results.h5"), "r")
seen = set()


def visit(name, obj):
    if not isinstance(obj, h5py.Group) or "columns" not in obj.attrs:
        return
    parts = name.split("/")
    flat = parts[-1] + ("_" + parts[-2] if len(parts) > 1 else "")
    seen.add(flat)
    if flat not in tables:
        fail("h5 table %s has no CSV file" % name)
        return
    head, cols = tables[flat]
    names = list(obj.attrs["columns"])
    axis = obj.attrs.get("axis_name")
    if (([axis] if axis is not None else []) + names) != head:
        fail("h5 %s: columns %s, CSV header %s" % (name, names, head))
        return
    k = 0
    if axis is not None:
        if obj.attrs["axis_unit"] != UNITS.get(axis):
            fail("h5 %s: axis unit %r" % (name, obj.attrs["axis_unit"]))
        if axis in obj:
            same("h5 %s axis" % name, obj[axis][()], cols[:, 0])
        else:
            a = obj.attrs["axis_start"] + np.arange(cols.shape[0]) * obj.attrs["axis_step"]
            same("h5 %s axis (start + i step)" % name, a, cols[:, 0])
        k = 1
    for i, c in enumerate(names):
        same("h5 %s/%s" % (name, c), obj[c][()], cols[:, k + i])
        if not isinstance(obj[c].attrs["unit"], str):
            fail("h5 %s/%s: no unit" % (name, c))


f.visititems(visit)
missing = set(tables) - seen
if missing:
    fail("CSV tables missing in results.h5: %s" % sorted(missing))

# the summary as attributes: every number of summary.json at its path (arrays of objects as h<harmonic>)
summ = json.load(open(os.path.join(H5, "summary.json")))


def attrs(node, path, get, what):
    for k, v in node.items():
        p = path + [k]
        if isinstance(v, bool) or isinstance(v, (int, float)):
            try:
                got = float(get(path, k))
            except KeyError:
                fail("%s %s: missing" % (what, "/".join(p)))
                continue
            want = float(v)
            if not (got == want or (math.isnan(got) and math.isnan(want))):
                fail("%s %s: %r, summary.json %r" % (what, "/".join(p), got, want))
        elif isinstance(v, dict):
            attrs(v, p, get, what)
        elif isinstance(v, list) and v and isinstance(v[0], dict) and "harmonic" in v[0]:
            for e in v:
                attrs(e, p + ["h%d" % e["harmonic"]], get, what)


attrs(summ, [], lambda path, k: f["/" + "/".join(path)].attrs[k], "h5 attribute")
f.close()

# MAT: a struct per table (flat name), the summary struct
m = scipy.io.loadmat(os.path.join(MAT, "results.mat"), simplify_cells=True)
for flat, (head, cols) in tables.items():
    if flat not in m:
        fail("mat: no variable %s" % flat)
        continue
    s = m[flat]
    for i, c in enumerate(head):
        if c in s:
            same("mat %s.%s" % (flat, c), s[c], cols[:, i])
        elif c + "_start" in s:
            a = s[c + "_start"] + np.arange(cols.shape[0]) * s[c + "_step"]
            same("mat %s axis" % flat, a, cols[:, i])
        else:
            fail("mat %s: no field %s" % (flat, c))


def mat_get(path, k):
    node = m["summary"]
    for p in path:
        node = node[p]
    return node[k]


attrs(summ, [], mat_get, "mat summary")

# NPY: the index lists a file per column (and explicit axes)
idx = json.load(open(os.path.join(NPY, "results_index.json")))
tabs = idx["tables"] if isinstance(idx, dict) else idx
for t in tabs:
    flat = t["name"] + ("_" + t["group"].split("/")[-1] if t.get("group") else "")
    if flat not in tables:
        fail("npy table %s has no CSV file" % flat)
        continue
    head, cols = tables[flat]
    off = 1 if t.get("axis") else 0
    if t.get("axis") and t["axis"].get("file"):
        same("npy %s axis" % flat, np.load(os.path.join(NPY, t["axis"]["file"])), cols[:, 0])
    for i, c in enumerate(t["columns"]):
        same("npy %s/%s" % (flat, c["name"]), np.load(os.path.join(NPY, c["file"])), cols[:, off + i])

if fails:
    for x in fails[:20]:
        print("FAIL:", x)
    sys.exit(1)
print("formats: %d tables equal in CSV, HDF5, MAT and NPY; the summary's numbers are attributes" % len(tables))
