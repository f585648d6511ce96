# SPDX-License-Identifier: GPL-3.0-or-later
"""rebsim.dataset reads what `rebsim dataset` writes: the folder (index.h5), a chunk file, a single
example and a run to failure, into numpy and pandas; labels equal manifest.csv, every example's
samples match its checksum (recomputed here in Python), impacts belong to their example."""
import csv
import json

import numpy as np
import pytest

import rebsim

pytest.importorskip("h5py")

SPEC = {"seed": 2385, "chunk_examples": 4, "bearing": "6205",
        "params": {"duration_s": 0.2, "fs_hz": 25000, "shaft_hz": {"uniform": [12, 25]}, "snr_db": 10},
        "classes": [{"fault": "healthy", "examples": 3}, {"fault": "outer", "examples": 3},
                    {"fault": "inner", "examples": 3}]}


@pytest.fixture(scope="module")
def out(tmp_path_factory, cli):
    import subprocess
    d = tmp_path_factory.mktemp("dataset")
    (d / "spec.json").write_text(json.dumps(SPEC))
    r = subprocess.run([cli, "dataset", d / "spec.json", "-o", d / "OUT", "--threads", "1", "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return d


def test_folder_into_numpy_and_pandas(out):
    with rebsim.dataset.open(out / "OUT") as ds:
        assert ds.n == 9 and len(ds) == 9 and ds.classes == ["healthy", "outer", "inner"]
        X = ds.X()
        assert X.shape == (9, 5000) and X.dtype == np.float32
        with open(out / "OUT" / "manifest.csv") as f:
            rows = list(csv.DictReader(f))
        assert list(ds.labels) == [r["class"] for r in rows]
        ex = ds.examples
        assert list(ex["class"]) == list(ds.labels)  # decoded strings (pandas)
        # every example's samples hash to its table checksum (FNV-1a of the float32 LE bytes)
        for i in range(ds.n):
            assert rebsim.dataset.checksum(ds.signal(i)) == int(ds.examples_array["checksum"][i])
            assert np.array_equal(ds.signal(i), X[i])
        # impacts: none for healthy; for outer one per 1/BPFO revolution (BPFO 3.5848)
        for i in range(ds.n):
            imp = ds.impacts_of(i)
            assert len(imp) == int(ds.examples_array["n_impacts"][i])
            if ds.labels[i] == "healthy":
                assert len(imp) == 0
            else:
                assert np.all(imp["example"] == ds.examples_array["example"][i])
        outer = np.flatnonzero(ds.labels == "outer")[0]
        imp = ds.impacts_of(outer)
        per = imp["period_s"][np.isfinite(imp["period_s"])]
        order = np.median(1 / (per * imp["shaft_hz"][:len(per)]))  # impacts per revolution
        assert order == pytest.approx(3.5848, rel=0.02)
        assert ds.attrs["format"] == "rebsim-dataset" and "synthetic" in ds.attrs["pulse_builtin"]


def test_chunk_and_single_example(out, run_cli):
    with rebsim.dataset.open(out / "OUT" / "data-000001.h5") as c, rebsim.dataset.open(out / "OUT") as all_:
        assert c.n == 4 and list(c.examples_array["example"]) == [4, 5, 6, 7]
        assert np.array_equal(c.X(), all_.X()[4:8])
    run_cli("dataset", out / "spec.json", "--only", 5, "-o", out / "x5.h5")
    with rebsim.dataset.open(out / "x5.h5") as one, rebsim.dataset.open(out / "OUT") as all_:
        assert one.n == 1 and np.array_equal(one.signal(0), all_.signal(5))


def test_run_to_failure(tmp, run_cli):
    spec = {"seed": 3, "run_to_failure": {"duration_s": 4, "law": "linear", "onset_s": 1, "severity_start": 0.1,
                                          "severity_end": 1, "window_s": 1, "block_s": 1, "fault": "outer",
                                          "bearing": "6205", "params": {"fs_hz": 10000}}}
    (tmp / "rtf.json").write_text(json.dumps(spec))
    run_cli("dataset", tmp / "rtf.json", "-o", tmp / "R", "--quiet")
    with rebsim.dataset.open(tmp / "R") as r:
        assert r.run_to_failure and len(r.signal()) == 40000
        w = r.windows
        assert list(w["index"]) == [0, 1, 2, 3] and w["severity"].iloc[0] == 0  # before the onset
        assert np.all(np.diff(np.asarray(w["severity"])) > 0)


def test_not_a_dataset(tmp):
    h5py = pytest.importorskip("h5py")
    with h5py.File(tmp / "other.h5", "w") as f:
        f["x"] = np.zeros(3)
    with pytest.raises(ValueError, match="not a rebsim dataset file"):
        rebsim.dataset.open(tmp / "other.h5")
    with pytest.raises(FileNotFoundError, match="no index.h5 or run.h5"):
        rebsim.dataset.open(tmp)
