# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading what `rebsim dataset` writes (layout: docs/dataset.md) with h5py, into numpy and pandas.

``rebsim.dataset.open(path)`` takes the output folder (its index.h5), index.h5 itself, one chunk
file data-CCCCCC.h5, a single example written with ``--only I -o x.h5``, or a run to failure's
run.h5. Signals are float32 as stored; nothing is read before it is asked for.

    with rebsim.dataset.open("OUT") as d:
        X, y = d.X(), d.labels          # [n, n_samples] float32, class names
        table = d.examples              # pandas DataFrame: labels and every parameter
        imp = d.impacts_of(7)           # ground truth of example 7

Needs Debian's python3-h5py (and python3-pandas for the tables; without pandas they are numpy
structured arrays).
"""
import os

import numpy as np

__all__ = ["open", "Dataset", "checksum"]


def _h5py():
    try:
        import h5py
    except ImportError as e:  # pragma: no cover - Debian's python3-h5py is a dependency
        raise ImportError("rebsim.dataset needs h5py (Debian: apt-get install python3-h5py)") from e
    return h5py


def _table(a):
    """A structured array as a pandas DataFrame with the byte strings decoded (numpy without pandas)."""
    try:
        import pandas as pd
    except ImportError:
        return a
    df = pd.DataFrame.from_records(a)
    for c in df.columns:
        if df[c].dtype == object and len(df) and isinstance(df[c].iloc[0], bytes):
            df[c] = df[c].str.decode("utf-8")
    return df


def checksum(x):
    """FNV-1a 64 of the little-endian bytes of float32 samples: the per-example checksum of the
    /examples table (docs/dataset.md)."""
    b = np.ascontiguousarray(x, dtype="<f4").tobytes()
    h = 0xCBF29CE484222325
    for byte in b:  # plain Python: an independent check of the C implementation
        h = ((h ^ byte) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


class Dataset:
    """An open dataset file. Attributes (root attributes of the file) in ``attrs``; ``n`` examples.

    examples   the /examples table (DataFrame): example, class, fault, seed, checksum, n_samples,
               offset, n_impacts, fs_hz, duration_s, speed, shaft_hz, ..., order, jitter, snr_db,
               severity, ...; empty for a run to failure
    labels     class name of each example (numpy array of str)
    signals    the h5py dataset /signals [n, n_samples] (lazy), or None for variable lengths
    signal(i)  example i's samples (float32), for either layout; run.h5: the whole signal
    X()        all signals as one [n, n_samples] array (equal lengths only)
    impacts    the /impacts table (DataFrame); impacts_of(i) those of example i
    windows    run to failure: the /windows table (index, t_start_s, t_end_s, severity, rul_s, rms,
               n_impacts)
    """

    def __init__(self, path):
        h5py = _h5py()
        p = os.fspath(path)
        if os.path.isdir(p):
            for name in ("index.h5", "run.h5"):
                if os.path.exists(os.path.join(p, name)):
                    p = os.path.join(p, name)
                    break
            else:
                raise FileNotFoundError(f"{path}: no index.h5 or run.h5 (not a finished `rebsim dataset` folder)")
        self.path = p
        self._f = h5py.File(p, "r")
        a = dict(self._f.attrs)
        self.attrs = {k: (v.decode() if isinstance(v, bytes) else v.item() if hasattr(v, "item") else v)
                      for k, v in a.items()}
        self.run_to_failure = "signal" in self._f and "examples" not in self._f
        if not self.run_to_failure and self.attrs.get("format") != "rebsim-dataset":
            self._f.close()
            raise ValueError(f"{path}: not a rebsim dataset file (format attribute {self.attrs.get('format')!r})")
        self._examples = None

    # ---- tables
    @property
    def n(self):
        return 0 if self.run_to_failure else int(self._f["examples"].shape[0])

    def __len__(self):
        return self.n

    @property
    def examples_array(self):
        """The /examples table as a numpy structured array (byte strings as stored)."""
        if self._examples is None:
            self._examples = self._f["examples"][:] if "examples" in self._f else np.empty(0)
        return self._examples

    @property
    def examples(self):
        return _table(self.examples_array)

    @property
    def labels(self):
        if self.run_to_failure:
            return np.empty(0, dtype=str)
        return np.array([c.decode() for c in self.examples_array["class"]])

    @property
    def classes(self):
        """Class names in class-index order (root attribute ``classes``)."""
        c = self.attrs.get("classes", "")
        return c.split(",") if c else []

    @property
    def impacts(self):
        return _table(self._f["impacts"][:])

    def impacts_of(self, i):
        """The impacts of example i (global index, the ``example`` column), as a numpy structured array."""
        imp = self._f["impacts"][:]
        return imp[imp["example"] == self._example_index(i)]

    @property
    def windows(self):
        return _table(self._f["windows"][:]) if "windows" in self._f else None

    # ---- signals
    @property
    def signals(self):
        return self._f["signals"] if "signals" in self._f else None

    def _example_index(self, i):
        if self.run_to_failure:
            return 0
        return int(self.examples_array["example"][i])

    def signal(self, i=0):
        """Samples of example i (row i of /examples), float32."""
        if self.run_to_failure:
            return self._f["signal"][:]
        if "signals" in self._f:
            return self._f["signals"][i]
        ex = self.examples_array
        o, m = int(ex["offset"][i]), int(ex["n_samples"][i])
        return self._f["signals_flat"][o:o + m]

    def X(self, dtype=np.float32):
        """All signals as one array [n, n_samples] (the 2-D layout: every example of equal length)."""
        if "signals" not in self._f:
            raise ValueError(f"{self.path}: examples of different lengths (signals_flat): read them with signal(i)")
        return np.asarray(self._f["signals"][:], dtype=dtype)

    def close(self):
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        if self.run_to_failure:
            return f"<rebsim.dataset.Dataset run to failure {self.path}: {self._f['signal'].shape[0]} samples>"
        return f"<rebsim.dataset.Dataset {self.path}: {self.n} examples, classes {self.classes}>"


def open(path):  # noqa: A001 - the module's verb, as h5py.File / builtins.open
    """Open a `rebsim dataset` output (see the module docstring); a Dataset."""
    return Dataset(path)


