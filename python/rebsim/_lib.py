# SPDX-License-Identifier: GPL-3.0-or-later
"""The shared library librebsim through ctypes: discovery, the C declarations, errors, numpy helpers.

Nothing here is compiled: ctypes calls the C functions directly (ABI mode). ctypes releases the
GIL for every call into a CDLL, and no Python callback is handed to the library, so long calls
let other Python threads run.

Library discovery, first found wins:
  1. the environment variable REBSIM_LIBRARY (a path to librebsim.so),
  2. a librebsim.so copied into this package (pip install after `make build`),
  3. the source tree's build folder (python/../build/librebsim.so, made by `make build`),
  4. an installed library: `pkg-config --variable=libdir rebsim`, then the dynamic linker's path
     (ldconfig cache, LD_LIBRARY_PATH).
"""
import ctypes
import ctypes.util
import os
import shutil
import subprocess
from ctypes import (POINTER, Structure, byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_uint64,
                    c_void_p)
from pathlib import Path

import numpy as np

from .errors import LibraryNotFoundError, error_from_code

_HERE = Path(__file__).resolve().parent
ENV_VAR = "REBSIM_LIBRARY"


def _candidates():
    """(description, path or None) for each place, in the order of the module docstring."""
    out = []
    env = os.environ.get(ENV_VAR)
    out.append((f"${ENV_VAR}" + (f" = {env}" if env else " (not set)"), env or None))
    bundled = sorted(_HERE.glob("librebsim.so*"))
    out.append((f"{_HERE}/librebsim.so (copied by pip install)", str(bundled[0]) if bundled else None))
    build = _HERE.parent.parent / "build" / "librebsim.so"
    out.append((f"{build} (run `make build` in the project folder)", str(build) if build.exists() else None))
    libdir = None
    if shutil.which("pkg-config"):
        try:
            r = subprocess.run(["pkg-config", "--variable=libdir", "rebsim"], capture_output=True, text=True,
                               timeout=10)
            libdir = r.stdout.strip() if r.returncode == 0 else None
        except (OSError, subprocess.SubprocessError):
            libdir = None
    pc = None
    if libdir:
        for name in ("librebsim.so", "librebsim.so.0"):
            if (Path(libdir) / name).exists():
                pc = str(Path(libdir) / name)
                break
    out.append(("pkg-config rebsim" + (f" (libdir {libdir})" if libdir else " (not found; after `cmake --install "
                                       "build --prefix P` set PKG_CONFIG_PATH=P/lib/pkgconfig)"), pc))
    found = ctypes.util.find_library("rebsim")
    out.append(("the dynamic linker's path (ldconfig, LD_LIBRARY_PATH)", found))
    return out


def _load():
    tried = []
    for what, path in _candidates():
        if path is None:
            tried.append(what)
            continue
        if what.startswith(f"${ENV_VAR}") and not Path(path).exists():
            raise LibraryNotFoundError(f"rebsim: {ENV_VAR}={path}: no such file")
        try:
            return ctypes.CDLL(path), path
        except OSError as e:
            if what.startswith(f"${ENV_VAR}"):
                raise LibraryNotFoundError(f"rebsim: {ENV_VAR}={path} cannot be loaded: {e}") from None
            tried.append(f"{what}: {path} cannot be loaded ({e})")
    raise LibraryNotFoundError("rebsim: librebsim not found; looked at " + "; ".join(tried))


lib, LIBRARY_PATH = _load()

# ------------------------------------------------------------------------------------------ errors

REB_OK = 0
ERANGE = -5


def _fn(name, restype, *argtypes):
    f = getattr(lib, name, None)
    if f is None:
        raise LibraryNotFoundError(f"rebsim: {LIBRARY_PATH} has no function {name}: the library is older than this "
                                   f"package (rebuild with `make build`, or set {ENV_VAR})")
    f.restype = restype
    f.argtypes = list(argtypes)
    return f


reb_strerror = _fn("reb_strerror", c_char_p, c_int)
reb_last_error = _fn("reb_last_error", c_char_p)
reb_clear_error = _fn("reb_clear_error", None)
reb_version = _fn("reb_version", c_char_p)


def last_error():
    return reb_last_error().decode("utf-8", "replace")


# ----------------------------------------------------------------------------------------- structs

class Impact(Structure):
    """reb_impact (impacts.h)."""
    _fields_ = [("index", c_size_t), ("t_s", c_double), ("start", c_size_t), ("period_s", c_double),
                ("shaft_hz", c_double), ("amplitude", c_double)]


#: numpy structured dtype laid out as reb_impact, with the column names of impacts.csv
IMPACT_DTYPE = np.dtype({
    "names": ["index", "t_s", "start_sample", "period_s", "shaft_hz", "amplitude"],
    "formats": [np.uintp, np.float64, np.uintp, np.float64, np.float64, np.float64],
    "offsets": [Impact.index.offset, Impact.t_s.offset, Impact.start.offset, Impact.period_s.offset,
                Impact.shaft_hz.offset, Impact.amplitude.offset],
    "itemsize": ctypes.sizeof(Impact)})


class GenjobInputs(Structure):
    """reb_genjob_inputs (genjob.h)."""
    _fields_ = [("pulse", POINTER(c_double)), ("n_pulse", c_size_t), ("pulse_fs_hz", c_double),
                ("pulse_synthetic", c_int), ("speed_t_s", POINTER(c_double)), ("speed_hz", POINTER(c_double)),
                ("speed_n", c_size_t), ("background", POINTER(c_double)), ("n_background", c_size_t),
                ("background_fs_hz", c_double)]


class ReadOptions(Structure):
    """reb_read_options (io.h)."""
    _fields_ = [("kind", c_int), ("fs_hz", c_double), ("variable", c_char_p), ("channel", c_size_t),
                ("start_s", c_double), ("length_s", c_double), ("remove_dc", c_int), ("resample_to_hz", c_double)]


class Signal(Structure):
    """reb_signal (io.h)."""
    _fields_ = [("x", POINTER(c_double)), ("n", c_size_t), ("fs_hz", c_double)]


class BearingGeometry(Structure):
    _fields_ = [("n_elements", c_size_t), ("element_diameter", c_double), ("pitch_diameter", c_double),
                ("contact_angle_rad", c_double)]


class BearingOrders(Structure):
    _fields_ = [("ftf", c_double), ("bpfo", c_double), ("bpfi", c_double), ("bsf", c_double), ("bsf2", c_double)]


class BearingEntry(Structure):
    _fields_ = [("name", c_char_p), ("alias", c_char_p), ("unit", c_char_p), ("source", c_char_p),
                ("geometry", BearingGeometry)]


class DecayConfig(Structure):
    _fields_ = [("window_s", c_double), ("drop_db", c_double), ("noise_factor", c_double)]


class HitConfig(Structure):
    _fields_ = [("fs_hz", c_double), ("full_scale", c_double), ("env_window_s", c_double),
                ("threshold_db", c_double), ("jump_db", c_double), ("lookback_s", c_double),
                ("refractory_s", c_double), ("flat_run", c_size_t), ("decay", DecayConfig)]


class Hit(Structure):
    _fields_ = [("onset", c_size_t), ("onset_s", c_double), ("end", c_size_t), ("peak", c_double),
                ("fraction", c_double), ("saturated", c_int), ("longest_flat", c_size_t), ("at_rail", c_size_t),
                ("decay_s", c_double), ("decayed", c_int), ("distinct", c_size_t)]


class RecordingStats(Structure):
    _fields_ = [("dc", c_double), ("noise_rms", c_double), ("range", c_double), ("rail_hi", c_double),
                ("rail_lo", c_double), ("rail_hi_count", c_size_t), ("rail_lo_count", c_size_t),
                ("starts_in_hit", c_int)]


class PulseSelectConfig(Structure):
    _fields_ = [("hits", HitConfig), ("adc_bits", c_uint), ("pre_trigger_s", c_double), ("length_s", c_double),
                ("keep_dc", c_int), ("exp_end", c_double)]


class PulseSelection(Structure):
    _fields_ = [("hits", POINTER(Hit)), ("n_hits", c_size_t), ("chosen", c_size_t), ("stats", RecordingStats),
                ("full_scale", c_double), ("pulse", POINTER(c_double)), ("n_pulse", c_size_t),
                ("start_s", c_double), ("h1_hits", c_size_t)]


class Resonance(Structure):
    _fields_ = [("freq_hz", c_double), ("amplitude", c_double), ("level_db", c_double)]


class PulseInspectConfig(Structure):
    _fields_ = [("lengths_s", POINTER(c_double)), ("n_lengths", c_size_t), ("max_peaks", c_size_t),
                ("half_width_hz", c_double), ("floor_db", c_double), ("exp_end", c_double)]


class PulseTrim(Structure):
    _fields_ = [("length_s", c_double), ("samples", c_size_t), ("resolution_hz", c_double),
                ("max_characteristic_hz", c_double), ("x", POINTER(c_double)), ("resonances", POINTER(Resonance)),
                ("n_resonances", c_size_t), ("agrees", POINTER(c_int)), ("n_agree", c_size_t)]


class PulseInspection(Structure):
    _fields_ = [("trims", POINTER(PulseTrim)), ("n_trims", c_size_t), ("reference", c_size_t)]


# ------------------------------------------------------------------------------------ declarations

dp = POINTER(c_double)
sp = POINTER(c_size_t)

# genjob.h
reb_genjob_params_create = _fn("reb_genjob_params_create", c_int, POINTER(c_void_p))
reb_genjob_params_destroy = _fn("reb_genjob_params_destroy", None, c_void_p)
reb_genjob_params_set_json = _fn("reb_genjob_params_set_json", c_int, c_void_p, c_char_p)
reb_genjob_params_load_meta = _fn("reb_genjob_params_load_meta", c_int, c_void_p, c_char_p)
reb_genjob_params_forget_input = _fn("reb_genjob_params_forget_input", c_int, c_void_p, c_char_p)
reb_genjob_params_json = _fn("reb_genjob_params_json", c_int, c_void_p, c_char_p, c_size_t, sp)
reb_genjob_params_validate = _fn("reb_genjob_params_validate", c_int, c_void_p)
reb_genjob_create = _fn("reb_genjob_create", c_int, POINTER(c_void_p), c_void_p, POINTER(GenjobInputs))
reb_genjob_destroy = _fn("reb_genjob_destroy", None, c_void_p)
reb_genjob_params_of = _fn("reb_genjob_params_of", c_void_p, c_void_p)
reb_genjob_length = _fn("reb_genjob_length", c_size_t, c_void_p)
reb_genjob_synth = _fn("reb_genjob_synth", c_void_p, c_void_p)
reb_genjob_pulse = _fn("reb_genjob_pulse", dp, c_void_p, sp)
reb_genjob_pulse_synthetic = _fn("reb_genjob_pulse_synthetic", c_int, c_void_p)
reb_genjob_next = _fn("reb_genjob_next", c_int, c_void_p, c_void_p, c_void_p, c_void_p, c_size_t, c_void_p,
                      c_size_t, sp, sp)
reb_genjob_impacts = _fn("reb_genjob_impacts", c_size_t, c_void_p)
reb_genjob_meta_json = _fn("reb_genjob_meta_json", c_int, c_void_p, c_char_p, c_size_t, sp)
# synth.h
reb_synth_frf = _fn("reb_synth_frf", dp, c_void_p, sp, dp)
# pulse.h
reb_pulse_builtin_length = _fn("reb_pulse_builtin_length", c_size_t, c_double)
reb_pulse_builtin_fill = _fn("reb_pulse_builtin_fill", c_int, c_double, c_void_p, c_size_t)
reb_pulse_builtin_label = _fn("reb_pulse_builtin_label", c_char_p)
reb_pulse_decay_time = _fn("reb_pulse_decay_time", c_int, c_void_p, c_size_t, c_double, c_double,
                           POINTER(DecayConfig), dp, POINTER(c_int))
reb_decay_config_default = _fn("reb_decay_config_default", DecayConfig)
reb_pulse_select_config_default = _fn("reb_pulse_select_config_default", PulseSelectConfig, c_double)
reb_pulse_select = _fn("reb_pulse_select", c_int, c_void_p, c_size_t, c_void_p, POINTER(PulseSelectConfig),
                       POINTER(PulseSelection))
reb_pulse_selection_free = _fn("reb_pulse_selection_free", None, POINTER(PulseSelection))
reb_pulse_inspect_config_default = _fn("reb_pulse_inspect_config_default", PulseInspectConfig)
reb_pulse_inspect = _fn("reb_pulse_inspect", c_int, c_void_p, c_size_t, c_double, POINTER(PulseInspectConfig),
                        POINTER(PulseInspection))
reb_pulse_inspection_free = _fn("reb_pulse_inspection_free", None, POINTER(PulseInspection))
# bearing.h
reb_bearing_catalogue_count = _fn("reb_bearing_catalogue_count", c_size_t)
reb_bearing_catalogue_get = _fn("reb_bearing_catalogue_get", POINTER(BearingEntry), c_size_t)
reb_bearing_lookup = _fn("reb_bearing_lookup", c_int, c_char_p, POINTER(POINTER(BearingEntry)))
reb_bearing_orders_compute = _fn("reb_bearing_orders_compute", c_int, POINTER(BearingGeometry),
                                 POINTER(BearingOrders))
reb_fault_kind_parse = _fn("reb_fault_kind_parse", c_int, c_char_p, POINTER(c_int))
reb_fault_kind_name = _fn("reb_fault_kind_name", c_char_p, c_int)
reb_bearing_order = _fn("reb_bearing_order", c_int, POINTER(BearingGeometry), c_int, dp)
# io.h
reb_read_options_default = _fn("reb_read_options_default", ReadOptions)
reb_file_kind_parse = _fn("reb_file_kind_parse", c_int, c_char_p, POINTER(c_int))
reb_signal_read = _fn("reb_signal_read", c_int, POINTER(Signal), c_char_p, POINTER(ReadOptions))
reb_signal_check_mono = _fn("reb_signal_check_mono", c_int, c_char_p, POINTER(ReadOptions))
reb_signal_free = _fn("reb_signal_free", None, POINTER(Signal))
reb_sha256 = _fn("reb_sha256", None, c_void_p, c_size_t, c_char_p)


# ------------------------------------------------------------------------------------------ helpers

def fspath(path):
    """A path (str or os.PathLike) as the bytes the C library takes (UTF-8, undecodable bytes kept)."""
    return os.fsencode(os.fspath(path))


_HUGE = 1 << 21  # a transparent huge page on x86-64 and arm64


def empty_f64(n):
    """A new float64 array of n samples for the library to write into. Above 4 MiB it starts on a
    2 MiB boundary (a view into a slightly larger allocation): numpy advises huge pages for such
    arrays, but only whole aligned 2 MiB stretches get them, and on virtual machines each 4 KiB
    page's first touch costs microseconds (12 ms of the 70 ms of a 600 s generation)."""
    if n * 8 < (1 << 22):
        return np.empty(n)
    buf = np.empty(n + _HUGE // 8)
    off = (-buf.ctypes.data % _HUGE) // 8
    return buf[off:off + n]


def as_f64(x, name):
    """x as a C-contiguous float64 1-D numpy array (a view when it already is one)."""
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional (got shape {a.shape})")
    return a


def ptr(a):
    """Pointer to the data of a numpy array (for c_void_p arguments)."""
    return a.ctypes.data_as(c_void_p)


def dptr(a):
    return a.ctypes.data_as(dp)


def json_text(getter, *args):
    """Call a `(args..., char *buf, size_t cap, size_t *len)` function twice: size, then text."""
    n = c_size_t(0)
    rc = getter(*args, None, 0, byref(n))
    if rc not in (REB_OK, ERANGE):
        raise_error(rc)
    buf = ctypes.create_string_buffer(n.value + 1)
    check(getter(*args, buf, n.value + 1, byref(n)))
    return buf.value.decode("utf-8")


def raise_error(rc, context=None):
    """Raise the RebsimError subclass of a negative return code with reb_last_error()'s message."""
    msg = last_error() or reb_strerror(rc).decode()
    raise error_from_code(rc, f"{context}: {msg}" if context else msg)


def check(rc, context=None):
    """Return None for REB_OK, else raise (see raise_error)."""
    if rc != REB_OK:
        raise_error(rc, context)
