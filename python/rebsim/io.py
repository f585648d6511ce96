# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading signals with the library's readers (include/rebsim/io.h): audio (libsndfile), raw
.f32/.f64, text tables, MATLAB .mat (libmatio), NumPy .npy."""
import os
import weakref
from ctypes import byref, c_int

import numpy as np

from . import _lib as L

__all__ = ["read", "SignalData"]


class SignalData:
    """One channel read from a file: ``x`` (float64 numpy array), ``fs`` (Hz), ``path``. Unpacks as
    ``x, fs = rebsim.read(path)``."""
    __slots__ = ("x", "fs", "path")

    def __init__(self, x, fs, path):
        self.x, self.fs, self.path = x, fs, path

    def __iter__(self):
        return iter((self.x, self.fs))

    def __len__(self):
        return len(self.x)

    def __array__(self, dtype=None):
        return self.x if dtype is None else self.x.astype(dtype)

    @property
    def t(self):
        return np.arange(len(self.x)) / self.fs

    def __repr__(self):
        return f"<rebsim.SignalData {len(self.x)} samples at {self.fs:g} Hz from {self.path}>"


def _owned_array(sig):
    """A numpy view of the library-owned samples of sig, freed (reb_signal_free) with the array."""
    if sig.n == 0:
        L.reb_signal_free(byref(sig))
        return np.empty(0)
    x = np.ctypeslib.as_array(sig.x, shape=(sig.n,))
    holder = L.Signal(sig.x, sig.n, sig.fs_hz)
    weakref.finalize(x, L.reb_signal_free, byref(holder))
    return x


def read(path, variable=None, channel=None, fs=None, *, start_s=0.0, length_s=0.0, remove_dc=False,
         resample_to=None, kind="auto"):
    """Read one channel of a signal file, as `rebsim` reads its inputs (docs/io.md).

    path : str or PathLike         audio (.wav .flac ...; integer PCM normalised to [-1, 1), float
                                   unscaled), .f32/.f64 raw little-endian (needs fs), text (.csv
                                   .txt .dat .tsv: one column with fs, or a time column first),
                                   .mat (variable by name), .npy (1-D or 2-D)
    variable : str                 .mat variable, or text column by header name (default: the only one)
    channel : int                  0-based channel / column; None = the only one (a multi-channel
                                   audio file is refused: choose one)
    fs : float, Hz                 the sampling rate when the file does not state it (checked
                                   against the file's when it does)
    start_s, length_s : s          cut a region (length 0 = to the end)
    remove_dc : bool               subtract the region's mean
    resample_to : float, Hz        convert to this rate (libsamplerate, best quality)
    kind : str                     'auto' (by extension), 'sndfile', 'f32', 'f64', 'text', 'mat', 'npy'

    Returns a SignalData (x float64 without a copy: the library's buffer, freed with the array; fs
    in Hz). Raises FileError (missing, unreadable), FormatError (malformed, truncated, NaN
    sample), NoDataError (empty, missing variable), InvalidParameterError (no rate: give fs),
    RangeError (channel or region beyond the data).
    """
    o = L.reb_read_options_default()
    k = c_int(0)
    L.check(L.reb_file_kind_parse(str(kind).encode(), byref(k)))
    o.kind = k.value
    o.fs_hz = 0.0 if fs is None else float(fs)
    var = None if variable is None else str(variable).encode()
    o.variable = var
    o.channel = 0 if channel is None else int(channel)
    o.start_s, o.length_s = float(start_s), float(length_s)
    o.remove_dc = 1 if remove_dc else 0
    o.resample_to_hz = 0.0 if resample_to is None else float(resample_to)
    p = L.fspath(path)
    if channel is None:
        rc = L.reb_signal_check_mono(p, byref(o))
        if rc:
            L.raise_error(rc)
    sig = L.Signal()
    rc = L.reb_signal_read(byref(sig), p, byref(o))
    if rc:
        msg = L.last_error().replace("give it with --fs", "give it with fs=")
        raise L.error_from_code(rc, msg)
    return SignalData(_owned_array(sig), sig.fs_hz, os.fspath(path))
