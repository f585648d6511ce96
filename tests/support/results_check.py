# SPDX-License-Identifier: GPL-3.0-or-later
"""Oracle of test_results: read the result files rebsim wrote with Debian's python3-h5py,
scipy.io.loadmat and numpy.load (and the csv module) and compare every array bit for bit with the
raw float64 copies the C test made of its in-memory arrays; units, axes, descriptions, attributes.
argv[1]: expected.json (dir, raw, tables, optional formats). Exit 0 passed, 1 failed, 77 skipped."""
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

doc = json.load(open(sys.argv[1]))
DIR, RAW = doc["dir"], doc["raw"]
fails = []


def fail(msg):
    fails.append(msg)


def raw(key, n):
    a = np.fromfile(os.path.join(RAW, key + ".f64"), dtype="<f8")
    assert a.size == n, (key, a.size, n)
    return a


def same_bits(what, got, want):
    got = np.ascontiguousarray(np.atleast_1d(np.asarray(got)))
    if got.dtype != np.dtype("<f8"):
        fail("%s: dtype %s, not float64" % (what, got.dtype))
        return
    got = got.reshape(-1)
    if got.tobytes() != want.tobytes():
        bad = np.nonzero(got.view("<u8") != want.view("<u8"))[0] if got.size == want.size else []
        fail("%s: values differ (%d vs %d values, first at %s)" % (what, got.size, want.size, bad[:3]))


def flat(t):
    return t["name"] + ("_" + t["group"].split("/")[-1] if t["group"] else "")


def path(t):
    return (t["group"] + "/" if t["group"] else "") + t["name"]


def same_num(what, got, want):
    got = float(got)
    if not (got == want or (math.isnan(got) and math.isnan(want))) or math.copysign(1, got) != math.copysign(1, want):
        fail("%s: %r, expected %r" % (what, got, want))


ATTRS = [("", "n_impacts", 82.0), ("", "pulse", "built-in SYNTHETIC pulse"),
         ("marker_sets/shaft", "peak_order", 4.8812345678901234), ("marker_sets/shaft", "sharpness", 0.731),
         ("marker_sets/bearing", "timing_error_s", float("nan")), ("marker_sets/bearing", "upper", float("-inf"))]


def check_h5(p):
    f = h5py.File(p, "r")
    for t in doc["tables"]:
        g = f[path(t)]
        names = [c["name"] for c in t["columns"]]
        if list(g.attrs["columns"]) != names:
            fail("h5 %s: columns %s" % (path(t), list(g.attrs["columns"])))
        if t["description"] is not None and g.attrs["description"] != t["description"]:
            fail("h5 %s: description" % path(t))
        for c in t["columns"]:
            d = g[c["name"]]
            if d.shape != (t["n"],):
                fail("h5 %s/%s: shape %s" % (path(t), c["name"], d.shape))
            same_bits("h5 %s/%s" % (path(t), c["name"]), d[()], raw(c["raw"], t["n"]))
            if d.attrs["unit"] != c["unit"]:
                fail("h5 %s/%s: unit %r" % (path(t), c["name"], d.attrs["unit"]))
        if "axis_name" in t:
            if g.attrs["axis_name"] != t["axis_name"] or g.attrs["axis_unit"] != t["axis_unit"]:
                fail("h5 %s: axis attributes" % path(t))
            if "axis_start" in t:
                same_num("h5 %s axis_start" % path(t), g.attrs["axis_start"], t["axis_start"])
                same_num("h5 %s axis_step" % path(t), g.attrs["axis_step"], t["axis_step"])
                a = g.attrs["axis_start"] + np.arange(t["n"]) * g.attrs["axis_step"]
                same_bits("h5 %s axis (start + i step)" % path(t), a, raw(t["axis_raw"], t["n"]))
            else:
                same_bits("h5 %s axis" % path(t), g[t["axis_name"]][()], raw(t["axis_raw"], t["n"]))
                if g[t["axis_name"]].attrs["unit"] != t["axis_unit"]:
                    fail("h5 %s: axis unit" % path(t))
    for grp, key, want in ATTRS:
        v = f[grp or "/"].attrs[key]
        if isinstance(want, str):
            if v != want:
                fail("h5 attribute %s/%s: %r" % (grp, key, v))
        else:
            same_num("h5 attribute %s/%s" % (grp, key), v, want)
    f.close()


def check_mat(p):
    m = scipy.io.loadmat(p, simplify_cells=True)
    for t in doc["tables"]:
        s = m[flat(t)]
        for c in t["columns"]:
            same_bits("mat %s.%s" % (flat(t), c["name"]), s[c["name"]], raw(c["raw"], t["n"]))
            if s["units"][c["name"]] != c["unit"]:
                fail("mat %s.units.%s: %r" % (flat(t), c["name"], s["units"][c["name"]]))
        if t["description"] is not None and s["description"] != t["description"]:
            fail("mat %s.description" % flat(t))
        if "axis_name" in t:
            if s["units"][t["axis_name"]] != t["axis_unit"]:
                fail("mat %s: axis unit" % flat(t))
            if "axis_start" in t:
                same_num("mat %s start" % flat(t), s[t["axis_name"] + "_start"], t["axis_start"])
                same_num("mat %s step" % flat(t), s[t["axis_name"] + "_step"], t["axis_step"])
            else:
                same_bits("mat %s axis" % flat(t), s[t["axis_name"]], raw(t["axis_raw"], t["n"]))
    for grp, key, want in ATTRS:
        node = m["summary"]
        for part in filter(None, grp.split("/")):
            node = node[part]
        v = node[key]
        if isinstance(want, str):
            if v != want:
                fail("mat summary %s.%s: %r" % (grp, key, v))
        else:
            same_num("mat summary %s.%s" % (grp, key), v, want)


def mat73_text(d):
    return "".join(chr(int(x)) for x in np.asarray(d[()]).ravel())


def check_mat73(p):
    try:
        scipy.io.loadmat(p)
        fail("mat73: scipy.io.loadmat read it: not a v7.3 file")
    except NotImplementedError:
        pass
    f = h5py.File(p, "r")
    for t in doc["tables"]:
        g = f[flat(t)]
        for c in t["columns"]:
            same_bits("mat73 %s.%s" % (flat(t), c["name"]), g[c["name"]][()], raw(c["raw"], t["n"]))
            if mat73_text(g["units"][c["name"]]) != c["unit"]:
                fail("mat73 %s.units.%s" % (flat(t), c["name"]))
        if "axis_name" in t and "axis_start" not in t:
            same_bits("mat73 %s axis" % flat(t), g[t["axis_name"]][()], raw(t["axis_raw"], t["n"]))
    same_num("mat73 summary.n_impacts", f["summary"]["n_impacts"][()].ravel()[0], 82.0)
    same_num("mat73 summary.marker_sets.shaft.peak_order",
             f["summary"]["marker_sets"]["shaft"]["peak_order"][()].ravel()[0], 4.8812345678901234)
    f.close()


def check_npy(d):
    idx = json.load(open(os.path.join(d, "results_index.json")))
    entries = {(e["group"], e["name"]): e for e in idx["tables"]}
    for t in doc["tables"]:
        e = entries[(t["group"], t["name"])]
        if e["rows"] != t["n"] or e.get("description") != t["description"]:
            fail("npy %s: rows or description" % path(t))
        for c, ec in zip(t["columns"], e["columns"]):
            a = np.load(os.path.join(d, ec["file"]))
            if a.dtype != np.dtype("<f8") or a.shape != (t["n"],):
                fail("npy %s: %s %s" % (ec["file"], a.dtype, a.shape))
            same_bits("npy " + ec["file"], a, raw(c["raw"], t["n"]))
            if ec["unit"] != c["unit"] or ec["name"] != c["name"]:
                fail("npy %s: name or unit" % ec["file"])
        want = [c["name"] for c in t["columns"]]
        if [ec["name"] for ec in e["columns"]] != want:
            fail("npy %s: column order" % path(t))
        expect_file = flat(t) + ".npy" if len(want) == 1 else None
        if expect_file and e["columns"][0]["file"] != expect_file:
            fail("npy %s: file %s" % (path(t), e["columns"][0]["file"]))
        if "axis_name" in t:
            ax = e["axis"]
            if ax["name"] != t["axis_name"] or ax["unit"] != t["axis_unit"]:
                fail("npy %s: axis" % path(t))
            if "axis_start" in t:
                same_num("npy %s start" % path(t), ax["start"], t["axis_start"])
                same_num("npy %s step" % path(t), ax["step"], t["axis_step"])
            else:
                same_bits("npy %s axis" % path(t), np.load(os.path.join(d, ax["file"])), raw(t["axis_raw"], t["n"]))
    for grp, key, want in ATTRS:
        node = idx["attributes"]
        for part in filter(None, grp.split("/")):
            node = node[part]
        v = node[key]
        if isinstance(want, str) or math.isfinite(want):
            if v != want:
                fail("npy attribute %s.%s: %r" % (grp, key, v))
        elif v is not None:
            fail("npy attribute %s.%s: %r, expected null (not finite)" % (grp, key, v))


def check_csv(d):
    for t in doc["tables"]:
        rows = list(csv.reader(open(os.path.join(d, flat(t) + ".csv"))))
        head = ([t["axis_name"]] if "axis_name" in t else []) + [c["name"] for c in t["columns"]]
        if rows[0] != head:
            fail("csv %s: header %s" % (flat(t), rows[0]))
        body = rows[1:]
        if len(body) != t["n"]:
            fail("csv %s: %d rows" % (flat(t), len(body)))
            continue
        cols = list(zip(*body)) if body else [()] * len(head)
        raws = ([t["axis_raw"]] if "axis_name" in t else []) + [c["raw"] for c in t["columns"]]
        for name, col, key in zip(head, cols, raws):
            got = np.array([float(v) for v in col], dtype="<f8")
            want = raw(key, t["n"])
            nan = np.isnan(want)
            if not np.array_equal(np.isnan(got), nan) or got[~nan].tobytes() != want[~nan].tobytes():
                fail("csv %s column %s: values differ" % (flat(t), name))


checks = {"h5": lambda: check_h5(os.path.join(DIR, "h5", "results.h5")),
          "mat": lambda: check_mat(os.path.join(DIR, "mat", "results.mat")),
          "mat73": lambda: check_mat73(os.path.join(DIR, "mat73", "results.mat")),
          "npy": lambda: check_npy(os.path.join(DIR, "npy")),
          "csv": lambda: check_csv(os.path.join(DIR, "csv"))}
formats = doc.get("formats", ["h5", "mat", "npy", "csv"])
for fmt in formats:
    try:
        checks[fmt]()
    except Exception as e:  # a missing key or file is a failure with its message
        fail("%s: %s: %s" % (fmt, type(e).__name__, e))
for m in fails[:20]:
    print("results_check:", m)
print("results_check: %s: %d tables, %d failures" % (",".join(formats), len(doc["tables"]), len(fails)))
sys.exit(1 if fails else 0)
