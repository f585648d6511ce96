# SPDX-License-Identifier: GPL-3.0-or-later
"""rebsim: rolling-element bearing vibration with a local fault under non-stationary speed, the
hybrid model of J. Jablonski, Energies 2022, 15(13), 4819 - numpy in, numpy out.

A thin layer over the C library librebsim (ctypes; no compiler needed): every number is computed
by the same code as the `rebsim` program, so the same parameters give the same samples and the
same meta.json.

    import rebsim
    g = rebsim.generate()                 # the paper's reference case (built-in SYNTHETIC pulse)
    g.signal, g.marker, g.speed           # float64 arrays at g.fs Hz
    g.impacts["t_s"], g.meta["summary"]   # ground truth, meta.json as a dict
    for b in rebsim.Synth(duration=3600).blocks(65536): ...   # bounded memory
    x, fs = rebsim.read("hits.wav")
    rebsim.bearing.orders("6205")["bpfo"]
    p = rebsim.pulse.select("hammer.wav").pulse

Errors raise rebsim.RebsimError subclasses with the library's one-line message (docs/python.md).
"""
from . import errors
from ._lib import LIBRARY_PATH
from .errors import (CanceledError, FileError, FormatError, InternalError, InvalidParameterError, LibraryNotFoundError,
                     NoDataError, OutOfMemoryError, RangeError, RebsimError, UnsupportedError)
from . import bearing, pulse, dataset
from .generate import Block, Generated, Synth, generate
from .generate import defaults as generate_defaults
from .io import SignalData, read
from .analysis import Analysis, Table, analyze

__version__ = _lib_version = __import__("rebsim._lib", fromlist=["reb_version"]).reb_version().decode()

__all__ = ["analyze", "Analysis", "Table", "generate", "Synth", "Generated", "Block", "generate_defaults", "read", "SignalData", "pulse",
           "bearing", "dataset", "errors", "RebsimError", "InvalidParameterError", "OutOfMemoryError",
           "FileError", "FormatError", "RangeError", "NoDataError", "UnsupportedError", "InternalError", "CanceledError",
           "LibraryNotFoundError", "LIBRARY_PATH", "__version__"]
