# SPDX-License-Identifier: GPL-3.0-or-later
"""The analysis of Sec. 3 (include/rebsim/analysis.h): ``rebsim.analyze`` runs the library's
pipeline object, the same one `rebsim analyze` runs, and returns its report: every array as a
table and every summary number, ``summary`` equal to the program's summary.json.
"""
import json
import math
import os
from ctypes import POINTER, Structure, byref, c_char_p, c_double, c_float, c_int, c_size_t, c_uint, c_void_p, cast, sizeof
from ctypes import pointer as ctypes_pointer

import numpy as np

from . import _lib as L
from .errors import InvalidParameterError

__all__ = ["analyze", "Analysis", "Table", "config_defaults"]

MAX_BANDS = 32
ENVELOPE, ORDER_SIGNAL, MARKER_WAVE = 1, 2, 4  # REB_PIPELINE_* array flags


class _Band(Structure):
    _fields_ = [("lo_hz", c_double), ("hi_hz", c_double)]


class _Spectrum(Structure):
    _fields_ = [("window", c_int), ("welch_segment", c_size_t)]


class _Mask(Structure):
    _fields_ = [("period_s", c_double), ("bands", _Band * MAX_BANDS), ("n_bands", c_size_t), ("floor_db", c_double)]


class _EnvelopeConfig(Structure):  # reb_envelope_config
    _fields_ = [("n", c_size_t), ("fs_hz", c_double), ("hp_hz", c_double), ("bp_hi_hz", c_double), ("order", c_int),
                ("lp_hz", c_double), ("lp_order", c_int), ("kind", c_int), ("remove_mean", c_int), ("window", c_int)]


class _LineConfig(Structure):  # reb_line_config
    _fields_ = [("harmonics", c_uint), ("tol_rel", c_double), ("tol_bins", c_double), ("band_rel", c_double)]


class _Fault(Structure):
    _fields_ = [("order", c_double), ("has_bearing", c_int), ("bearing", L.BearingGeometry), ("kind", c_int),
                ("lines", _LineConfig)]


class _Tacho(Structure):
    _fields_ = [("threshold", c_double), ("hysteresis", c_double), ("falling", c_int), ("pulses_per_rev", c_uint)]


class _Order(Structure):
    _fields_ = [("samples_per_cycle", c_size_t), ("interp", c_int), ("map", c_int), ("antialias_hz", c_double),
                ("antialias_order", c_int), ("sharpness_band_order", c_double), ("track", c_int)]


class _Band(Structure):  # band selection (docs/diagnose.md)
    _fields_ = [("select", c_int), ("criterion", c_int), ("levels", c_uint), ("min_bw_hz", c_double),
                ("f_lo_hz", c_double), ("f_hi_hz", c_double), ("max_samples", c_size_t)]


class _DiagConfig(Structure):  # reb_diag_config (diagnose.h)
    _fields_ = [("shaft_rate", c_double), ("tol_rel", c_double), ("tol_bins", c_uint), ("shaft_tol_rel", c_double),
                ("shaft_mask_bins", c_uint), ("floor_rel", c_double), ("floor_bins", c_uint), ("f_min", c_double),
                ("f_max", c_double), ("harmonics", c_uint), ("sidebands", c_uint), ("alpha", c_double)]


class _Diagnose(Structure):  # fault-class evidence
    _fields_ = [("enable", c_int), ("has_bearing", c_int), ("bearing", L.BearingGeometry), ("cfg", _DiagConfig)]


class PipelineConfig(Structure):  # reb_pipeline_config
    _fields_ = [("struct_size", c_size_t), ("fs_hz", c_double), ("spectrum", _Spectrum), ("mask", _Mask),
                ("envelope", _EnvelopeConfig), ("fault", _Fault), ("tacho", _Tacho), ("order", _Order),
                ("band", _Band), ("prewhiten", c_int), ("diagnose", _Diagnose), ("fft_exact", c_int), ("threads", c_uint), ("emit", c_void_p), ("emit_ctx", c_void_p),
                ("retain", c_int), ("arrays", c_uint), ("progress", c_void_p), ("progress_ctx", c_void_p),
                ("cancel", c_void_p), ("cancel_user", c_void_p)]


class TacholessConfig(Structure):  # reb_tacholess_config (tacholess.h)
    _fields_ = [("fs_hz", c_double), ("n", c_size_t), ("order", c_double), ("rpm_lo", c_double),
                ("rpm_hi", c_double), ("start_rpm", c_double), ("source", c_int), ("hp_hz", c_double),
                ("bp_hi_hz", c_double), ("lp_hz", c_double), ("filter_order", c_int), ("f_max_hz", c_double),
                ("harmonics", c_uint), ("window_s", c_double), ("hop_s", c_double), ("n_speeds", c_size_t),
                ("accel_rpm_s", c_double), ("bandwidth_hz", c_double), ("iterations", c_uint),
                ("refine_harmonics", c_uint), ("cancel", c_void_p), ("cancel_user", c_void_p)]


class _TacholessReport(Structure):  # reb_tacholess_report
    _fields_ = [("n_frames", c_size_t), ("window_s", c_double), ("hop_s", c_double), ("fs_analysis_hz", c_double),
                ("f_max_hz", c_double), ("bandwidth_hz", c_double), ("mean_rpm", c_double), ("min_rpm", c_double),
                ("max_rpm", c_double), ("ridge_score", c_double), ("frames_at_limit", c_size_t),
                ("span_lo_s", c_double), ("span_hi_s", c_double)]


class _TacholessError(Structure):  # reb_tacholess_error
    _fields_ = [("rms_pct", c_double), ("max_pct", c_double), ("mean_pct", c_double), ("mean_true_hz", c_double),
                ("n", c_size_t)]


class PipelineInput(Structure):  # reb_pipeline_input
    _fields_ = [("struct_size", c_size_t), ("x", POINTER(c_double)), ("x_f32", POINTER(c_float)), ("n", c_size_t),
                ("unit", c_char_p), ("marker_times_s", POINTER(c_double)), ("n_marker_times", c_size_t),
                ("marker_array", POINTER(c_double)), ("marker_order", c_double), ("tacho", POINTER(c_double)),
                ("speed_hz", POINTER(c_double)), ("rpm", c_double), ("tacholess", POINTER(TacholessConfig)),
                ("true_speed_hz", POINTER(c_double)),
                ("impact_times_s", POINTER(c_double)), ("n_impacts", c_size_t), ("pulse", POINTER(c_double)),
                ("n_pulse", c_size_t), ("release", c_void_p), ("release_ctx", c_void_p)]


class _Line(Structure):  # reb_pipeline_line
    _fields_ = [("harmonic", c_uint), ("nominal", c_double), ("found", c_int), ("peak", c_double),
                ("interpolated", c_double), ("amplitude", c_double), ("prominence", c_double),
                ("sharpness", c_double), ("sharpness_peak", c_double), ("peak_to_mean", c_double),
                ("peak_amplitude", c_double), ("noise_floor", c_double), ("floor_threshold", c_double),
                ("above_floor", c_int)]


class _Set(Structure):  # reb_pipeline_set
    _fields_ = [("kind", c_int), ("label", c_char_p), ("markers", c_size_t), ("marker_order", c_double),
                ("mean_shaft_hz", c_double), ("has_speed_error", c_int), ("speed_rms_error_hz", c_double),
                ("speed_max_error_hz", c_double), ("timing_compared", c_size_t), ("timing_mean_error_s", c_double),
                ("timing_rms_error_s", c_double), ("timing_max_error_s", c_double), ("tracked", c_int),
                ("samples_per_cycle", c_size_t), ("cycles", c_size_t), ("cycles_used", c_size_t),
                ("angle_samples", c_size_t), ("revolutions", c_double), ("order_bin", c_double),
                ("n_fault_orders", c_size_t), ("fault_orders", POINTER(_Line)),
                ("diagnosis", c_void_p)]  # const reb_pipeline_diagnosis * (not mirrored: summary.json has it)


class _Transform(Structure):
    _fields_ = [("what", c_char_p), ("n", c_size_t), ("factor1", c_size_t), ("factor2", c_size_t)]


class _MaskReport(Structure):  # reb_mask_report
    _fields_ = [("n_compared", c_size_t), ("offset_db", c_double), ("mean_dev_db", c_double),
                ("max_diff_db", c_double), ("max_dev_db", c_double), ("corr_db", c_double),
                ("n_bands_found", c_size_t)]


class _EnvelopeReport(Structure):
    _fields_ = [("hp_hz", c_double), ("bp_hi_hz", c_double), ("lp_hz", c_double), ("filter_order", c_int),
                ("lp_order", c_int), ("squared", c_int), ("has_strongest", c_int), ("strongest_hz", c_double),
                ("strongest_amplitude", c_double), ("n_lines", c_size_t), ("lines", POINTER(_Line))]


class PipelineReport(Structure):  # reb_pipeline_report
    _fields_ = [("fs_hz", c_double), ("samples", c_size_t), ("samples_used", c_size_t), ("duration_s", c_double),
                ("fault_order", c_double), ("mean_shaft_hz", c_double), ("mean_shaft_source", c_char_p),
                ("rpm", c_double), ("fault_hz", c_double), ("bin_hz", c_double), ("has_welch", c_int),
                ("welch_segment", c_size_t), ("welch_segments", c_size_t), ("welch_bin_hz", c_double),
                ("envelope", _EnvelopeReport), ("has_tacholess", c_int), ("tacholess_order", c_double),
                ("tacholess", _TacholessReport), ("tacholess_has_error", c_int),
                ("tacholess_error", _TacholessError), ("tacholess_span_error", _TacholessError),
                ("has_mask", c_int), ("mask_period_s", c_double),
                ("mask_resolution_hz", c_double), ("mask_period_source", c_char_p), ("mask_samples", c_size_t),
                ("mask_peak_hz", c_double), ("mask_peak_lo_hz", c_double), ("mask_peak_hi_hz", c_double),
                ("mask", _MaskReport), ("n_sets", c_size_t), ("sets", POINTER(_Set)), ("n_transforms", c_size_t),
                ("transforms", POINTER(_Transform)), ("n_notes", c_size_t), ("notes", POINTER(c_char_p))]


class _Column(Structure):  # reb_results_column
    _fields_ = [("name", c_char_p), ("unit", c_char_p), ("x", POINTER(c_double))]


class _Table(Structure):  # reb_results_table
    _fields_ = [("group", c_char_p), ("name", c_char_p), ("description", c_char_p), ("n", c_size_t),
                ("axis_name", c_char_p), ("axis_unit", c_char_p), ("axis", POINTER(c_double)),
                ("axis_start", c_double), ("axis_step", c_double), ("n_columns", c_size_t),
                ("columns", POINTER(_Column))]


_f = L._fn
reb_pipeline_config_default = _f("reb_pipeline_config_default", PipelineConfig, c_double)
reb_pipeline_input_init = _f("reb_pipeline_input_init", None, POINTER(PipelineInput))
reb_pipeline_create = _f("reb_pipeline_create", c_int, POINTER(c_void_p), POINTER(PipelineConfig))
reb_pipeline_run = _f("reb_pipeline_run", c_int, c_void_p, POINTER(PipelineInput))
reb_pipeline_report_get = _f("reb_pipeline_report_get", POINTER(PipelineReport), c_void_p)
reb_pipeline_table_count = _f("reb_pipeline_table_count", c_size_t, c_void_p)
reb_pipeline_table = _f("reb_pipeline_table", POINTER(_Table), c_void_p, c_size_t)
reb_pipeline_summary_json = _f("reb_pipeline_summary_json", c_int, c_void_p, c_char_p, POINTER(c_void_p))
reb_pipeline_destroy = _f("reb_pipeline_destroy", None, c_void_p)
reb_free = _f("reb_free", None, c_void_p)
reb_tacholess_config_default = _f("reb_tacholess_config_default", TacholessConfig, c_double, c_size_t, c_double,
                                  c_double, c_double)

_WINDOWS = ("none", "hann", "flattop")
_INTERPS = ("linear", "cspline", "steffen")
_MAPS = ("linear", "cubic")


def _s(b):
    return b.decode("utf-8", "replace") if b is not None else None


def config_defaults(fs=25000.0):
    """The pipeline's defaults (reb_pipeline_config_default) for a record at fs Hz, as a dict."""
    c = reb_pipeline_config_default(float(fs))
    e, fl, o = c.envelope, c.fault.lines, c.order
    return {"hp": e.hp_hz, "lp": e.lp_hz, "band_hi": e.bp_hi_hz, "filter_order": e.order, "lp_order": e.lp_order,
            "squared": e.kind == 1, "window": _WINDOWS[c.spectrum.window], "welch": c.spectrum.welch_segment,
            "mask_floor": c.mask.floor_db, "harmonics": fl.harmonics, "tol": fl.tol_rel, "spc": o.samples_per_cycle,
            "interp": _INTERPS[o.interp], "map": _MAPS[o.map], "antialias": o.antialias_hz,
            "sharpness_band": o.sharpness_band_order, "tacho_ppr": c.tacho.pulses_per_rev, "threads": c.threads,
            "fft_exact": bool(c.fft_exact)}


class Table:
    """One array table of the report: ``axis`` (numpy; explicit, or uniform axis_start + i axis_step),
    ``axis_name``/``axis_unit``, ``columns`` (dict name -> numpy float64 array, viewing the library's
    memory: no copy; kept alive by the arrays themselves), ``units`` (dict name -> unit),
    ``group``, ``name``, ``description``. ``t["amplitude"]`` is a column."""

    def __init__(self, t, owner):
        self.group, self.name, self.description = _s(t.group) or "", _s(t.name), _s(t.description)
        self.n, self.axis_name, self.axis_unit = int(t.n), _s(t.axis_name), _s(t.axis_unit)
        self.axis_start, self.axis_step = t.axis_start, t.axis_step
        self.columns, self.units = {}, {}
        for k in range(t.n_columns):
            c = t.columns[k]
            self.columns[_s(c.name)] = _view(c.x, self.n, owner)
            self.units[_s(c.name)] = _s(c.unit)
        if self.axis_name is None:
            self.axis = None
        elif t.axis:
            self.axis = _view(t.axis, self.n, owner)
        else:
            self.axis = self.axis_start + self.axis_step * np.arange(self.n)

    @property
    def path(self):
        return f"{self.group}/{self.name}" if self.group else self.name

    def __getitem__(self, name):
        return self.columns[name]

    def __len__(self):
        return self.n

    def __repr__(self):
        return f"<rebsim Table {self.path}: {self.n} rows, {self.axis_name} [{self.axis_unit}], {list(self.columns)}>"


class _Owner:
    """Holds the pipeline object; destroyed when the report and every array view of it are gone."""

    def __init__(self, p):
        self.p = p

    def __del__(self):
        if self.p:
            reb_pipeline_destroy(self.p)
            self.p = None


def _view(ptr, n, owner):
    if n == 0 or not ptr:
        return np.empty(0)
    buf = (c_double * n).from_address(cast(ptr, c_void_p).value)
    buf._owner = owner  # the array's memoryview keeps buf, buf keeps the pipeline
    return np.ctypeslib.as_array(buf)


def _line(ln):
    return {k: getattr(ln, k) for k, _ in _Line._fields_} | {"found": bool(ln.found), "above_floor": bool(ln.above_floor)}


def _report_dict(r):
    """The C report as a dict of full-precision numbers (summary.json holds 12 digits)."""
    e = r.envelope
    d = {k: getattr(r, k) for k in ("fs_hz", "samples", "samples_used", "duration_s", "fault_order", "mean_shaft_hz",
                                    "rpm", "fault_hz", "bin_hz", "welch_segment", "welch_segments", "welch_bin_hz",
                                    "mask_period_s", "mask_resolution_hz", "mask_samples", "mask_peak_hz",
                                    "mask_peak_lo_hz", "mask_peak_hi_hz")}
    d["mean_shaft_source"] = _s(r.mean_shaft_source)
    d["mask_period_source"] = _s(r.mask_period_source)
    d["has_welch"], d["has_mask"] = bool(r.has_welch), bool(r.has_mask)
    d["envelope"] = {k: getattr(e, k) for k in ("hp_hz", "bp_hi_hz", "lp_hz", "filter_order", "lp_order",
                                                "strongest_hz", "strongest_amplitude")}
    d["envelope"]["squared"], d["envelope"]["has_strongest"] = bool(e.squared), bool(e.has_strongest)
    d["envelope"]["lines"] = [_line(e.lines[i]) for i in range(e.n_lines)]
    d["mask"] = {k: getattr(r.mask, k) for k, _ in _MaskReport._fields_}
    d["has_tacholess"] = bool(r.has_tacholess)
    if r.has_tacholess:
        d["tacholess"] = {k: getattr(r.tacholess, k) for k, _ in _TacholessReport._fields_}
        d["tacholess"]["order"] = r.tacholess_order
        if r.tacholess_has_error:
            d["tacholess"]["error"] = {k: getattr(r.tacholess_error, k) for k, _ in _TacholessError._fields_}
            d["tacholess"]["span_error"] = {k: getattr(r.tacholess_span_error, k) for k, _ in _TacholessError._fields_}
    sets = []
    for i in range(r.n_sets):
        s = r.sets[i]
        sd = {k: getattr(s, k) for k, _ in _Set._fields_ if k not in ("label", "fault_orders", "n_fault_orders")}
        sd["label"] = _s(s.label)
        sd["has_speed_error"], sd["tracked"] = bool(s.has_speed_error), bool(s.tracked)
        sd["fault_orders"] = [_line(s.fault_orders[k]) for k in range(s.n_fault_orders)]
        sets.append(sd)
    d["sets"] = sets
    d["transforms"] = [{"what": _s(r.transforms[i].what), "n": r.transforms[i].n, "factor1": r.transforms[i].factor1,
                        "factor2": r.transforms[i].factor2} for i in range(r.n_transforms)]
    d["notes"] = [_s(r.notes[i]) for i in range(r.n_notes)]
    return d


class Analysis:
    """The report of one run of the pipeline.

    summary   the summary as a dict: what `rebsim analyze` writes in summary.json (12 significant
              digits), with the caller's input description first (rebsim.analyze: "signal")
    report    the same numbers at full precision, as a dict (fs_hz, samples, samples_used, fault_order,
              mean_shaft_hz, fault_hz, envelope {lines...}, mask {...}, sets [{label, markers, ...,
              fault_orders [...]}], transforms, notes)
    tables    every array, a dict "group/name" -> Table (spectrum, spectrum_welch, mask, envelope,
              envelope_spectrum, marker_sets/<set>/markers, speed, order_signal, order_spectrum,
              marker_wave)
    notes     what was skipped and why
    """

    def __init__(self, summary, report, tables):
        self.summary, self.report, self.tables = summary, report, tables
        self.notes = report["notes"]

    def __getitem__(self, path):
        return self.tables[path]

    def table(self, name, marker_set=None):
        """A table by name, of a marker set ('pregenerated', 'tacho', 'shaft', 'bearing') or top level;
        None when absent."""
        return self.tables.get(f"marker_sets/{marker_set}/{name}" if marker_set else name)

    @property
    def spectrum(self):
        return self.tables.get("spectrum")

    @property
    def envelope_spectrum(self):
        return self.tables.get("envelope_spectrum")

    @property
    def sets(self):
        """The marker sets' labels, in the report's order."""
        return [s["label"] for s in self.report["sets"]]

    def order_spectrum(self, marker_set):
        return self.table("order_spectrum", marker_set)

    def __repr__(self):
        r = self.report
        return (f"<rebsim.Analysis {r['samples']} samples at {r['fs_hz']:g} Hz, fault order {r['fault_order']:g}, "
                f"sets {self.sets}, {len(self.tables)} tables>")


# option names for the configuration and input fields the library's messages name
_FIELD_NAMES = {"spectrum.window": "window", "spectrum.welch_segment": "welch", "mask.bands": "bands",
                "mask.floor_db": "mask_floor", "envelope.hp_hz": "hp", "envelope.bp_hi_hz": "band_hi",
                "envelope.lp_hz": "lp", "envelope.order": "filter_order", "envelope.lp_order": "filter_order",
                "fault.order": "order", "fault.harmonics": "harmonics", "fault.tol_rel": "tol",
                "tacho.threshold": "tacho_threshold", "tacho.hysteresis": "tacho_hysteresis",
                "tacho.pulses_per_rev": "tacho_ppr", "order.samples_per_cycle": "spc",
                "order.antialias_hz": "antialias", "order.sharpness_band_order": "sharpness_band",
                "threads": "threads", "fs_hz": "fs", "input.marker_order": "marker_order", "input.rpm": "rpm",
                "input.marker_array": "marker_array", "input.marker_times_s": "markers", "input.tacho": "tacho",
                "input.speed_hz": "speed", "input.n_pulse": "pulse", "input.tacholess": "speed_from_vibration"}


def _raise(rc):
    msg = L.last_error() or L.reb_strerror(rc).decode()
    field = msg.split(":", 1)[0]
    if field in _FIELD_NAMES:
        msg = f"{msg} (keyword {_FIELD_NAMES[field]})"
    raise L.error_from_code(rc, msg)


def _choice(name, v, names):
    try:
        return names.index(str(v).lower())
    except ValueError:
        raise InvalidParameterError(f"{name}: unknown value {v!r} ({', '.join(names)})") from None


def _same_length(name, a, n):
    a = L.as_f64(a, name)
    if len(a) != n:
        raise InvalidParameterError(f"{name}: {len(a)} samples, the signal has {n} (they must have the same length)")
    return a


def _tacholess_config(fs, n, c, order, bearing, fault, rpm_range, start_rpm, track_order, track, harmonics, window,
                      hop, speeds, accel, bandwidth, iterations, refine_harmonics):
    """The tacholess configuration of a run, as `rebsim analyze --speed-from-vibration` makes it: the
    library's defaults for the order and range, the envelope band of the pipeline's configuration."""
    if rpm_range is None:
        raise InvalidParameterError("rpm_range=(LO, HI) is needed: the shaft speeds (rpm) to search")
    lo, hi = (float(v) for v in rpm_range)
    if not (lo > 0 and hi > lo):
        raise InvalidParameterError(f"rpm_range: ({lo:g}, {hi:g}) must be LO, HI in rpm with 0 < LO < HI")
    q = track_order if track_order is not None else order
    if q is None and bearing is not None:
        from .bearing import order as bearing_order
        q = bearing_order(bearing, fault)
    if q is None or not float(q) > 0:
        raise InvalidParameterError("speed_from_vibration: give the order of the tracked component (order, "
                                    "bearing/fault or track_order)")
    t = reb_tacholess_config_default(fs, n, float(q), lo, hi)
    t.order = float(q)
    if start_rpm is not None:
        t.start_rpm = float(start_rpm)
    t.source = _choice("track", track, ("envelope", "direct"))
    for attr, v, kind in (("harmonics", harmonics, int), ("window_s", window, float), ("hop_s", hop, float),
                          ("n_speeds", speeds, int), ("accel_rpm_s", accel, float),
                          ("bandwidth_hz", bandwidth, float), ("iterations", iterations, int),
                          ("refine_harmonics", refine_harmonics, int)):
        if v is not None:
            setattr(t, attr, kind(v))
    e = c.envelope
    t.hp_hz, t.bp_hi_hz, t.lp_hz, t.filter_order = e.hp_hz, e.bp_hi_hz, e.lp_hz, e.order
    return t


def analyze(x, fs=None, *, rpm=None, speed=None, speed_unit="hz", markers=None, marker_array=None,
            marker_order=None, tacho=None, order=None, bearing=None, fault=None, impacts=None, true_speed=None,
            pulse=None, hp=None, lp=None, band_hi=None, filter_order=None, squared=None, window=None, welch=None,
            bands=None, mask_floor=None, mask_period=None, harmonics=None, tol=None, spc=None, interp=None,
            map=None, antialias=None, sharpness_band=None, tacho_threshold=None, tacho_hysteresis=None,
            tacho_ppr=None, tacho_falling=False, fft_exact=None, threads=None, arrays=("envelope", "order_signal"),
            unit=None, variable=None, channel=None, speed_from_vibration=False, rpm_range=None, start_rpm=None,
            track_order=None, track="envelope", track_harmonics=None, track_window=None, track_hop=None,
            track_speeds=None, track_accel=None, bandwidth=None, iterations=None, refine_harmonics=None):
    """Analyse a signal as Sec. 3 does (`rebsim analyze`): spectrum and the single-pulse mask,
    envelope (high-pass, envelope, low-pass) and its spectrum with the fault lines, marker sets,
    angular resampling and the envelope order spectra with their sharpness.

    x : array, path or Generated   the signal (float64 or float32 array at fs Hz; a file read with
                                   rebsim.read(path, variable, channel, fs); or a rebsim.generate()
                                   result, which gives fs, the pre-generated markers (its marker
                                   array), its speed (reconstructed markers and the truth), its
                                   impacts, its base pulse and its order, as `rebsim analyze` takes
                                   them from a generate folder; explicit arguments win)
    speed information (any of):
      rpm : rev/min                a constant shaft speed
      speed : array                the shaft speed at every sample (speed_unit 'hz' or 'rpm'):
                                   markers reconstructed at the shaft rate (Formula 3) and the
                                   bearing rate (Formula 4)
      markers : array of s         pre-generated marker times (or marker_array: 1.0 at each pulse
                                   start, n samples); marker_order = marker cycles per revolution
                                   [the fault order]
      tacho : array                a tacho pulse train (tacho_threshold [(min + max) / 2],
                                   tacho_hysteresis [(max - min) / 10], tacho_ppr [{tacho_ppr}],
                                   tacho_falling)
      speed_from_vibration : bool  also the speed estimated from the signal itself, no tacho
                                   (tacholess.h: marker sets vibration_shaft, vibration_bearing;
                                   tables tacholess/speed, tacholess/ridge): rpm_range=(LO, HI)
                                   required; start_rpm, track_order [the fault order], track
                                   ('envelope' or 'direct'), track_harmonics, track_window [s],
                                   track_hop [s], track_speeds, track_accel [rpm/s], bandwidth
                                   [Hz], iterations, refine_harmonics as `rebsim analyze
                                   --speed-from-vibration` (defaults: reb_tacholess_config_default)
    order : float                  characteristic order; or bearing (a catalogue name or a geometry
                                   dict) with fault ('outer', 'inner', 'ball', 'ball2', 'cage')
    impacts : array of s           true impact times (timing errors, the mask's period)
    true_speed : array             the true shaft speed [Hz] for the speed errors (default: speed)
    pulse : array or Pulse         base pulse at fs for the spectral mask (Sec. 3.1.1)
    hp, lp, band_hi : Hz           envelope high-pass [{hp}], low-pass [{lp}], band-pass top [{band_hi}: off]
    filter_order : int             Butterworth order per pass of both filters [{filter_order}]
    squared : bool                 squared envelope instead of |analytic signal| [{squared}]
    window : str                   'none', 'hann' or 'flattop' for every spectrum [{window}]
    welch : int                    also the Welch amplitude average with segments of N samples [off]
    bands : [(lo, hi), ...] Hz     resonance bands of the mask comparison [found: within mask_floor
                                   [{mask_floor}] dB of the mask maximum]; mask_period [s]
    harmonics : int                fault harmonics reported [{harmonics}]; tol: line search
                                   half-width relative to the line [{tol}]
    spc : int                      angle samples per marker cycle [{spc}: automatic]; interp
                                   [{interp}], map [{map}], antialias [{antialias}: off] Hz,
                                   sharpness_band [{sharpness_band}] orders
    fft_exact : bool               keep every sample and cycle [{fft_exact}: FFT-friendly lengths]
    threads : int                  [{threads}: every core]; the results do not depend on it
    arrays : tuple                 long series to make: 'envelope', 'order_signal', 'marker_wave'
    unit : str                     unit of the signal's values (tables' units) [g for a Generated
                                   with the built-in pulse]

    Returns an Analysis: ``summary`` (== summary.json of `rebsim analyze` for the same inputs and
    options, its own "signal" member aside), ``report`` (full precision), ``tables``. The signal is
    not copied when it is already a float64 or float32 array. Raises a RebsimError subclass; a
    configuration field's message ends with the keyword that sets it.
    """
    from .generate import Generated
    from .pulse import Pulse
    described = {"signal": "array"}
    if isinstance(x, Generated):
        g = x
        described = {"signal": "rebsim.generate()"}
        x, fs = g.signal, g.fs if fs is None else fs
        # as `rebsim analyze DIR`: with the speed from the vibration, the true speed is the truth only
        if rpm is None and speed is None and not speed_from_vibration:
            speed = g.speed
        if true_speed is None and speed is None:
            true_speed = g.speed
        if markers is None and marker_array is None and tacho is None and not speed_from_vibration:
            marker_array = g.marker
        if impacts is None:
            impacts = g.impacts["t_s"]
        if pulse is None:
            pulse = g.pulse.x
        if order is None and bearing is None:
            order = g.meta["parameters"]["order"]
        if unit is None and g.pulse.synthetic:
            unit = "g"
    elif isinstance(x, (str, bytes)) or hasattr(x, "__fspath__"):
        from .io import read
        s = read(x, variable=variable, channel=channel, fs=fs)
        described = {"signal": os.fspath(x)}
        x, fs = s.x, s.fs
    if fs is None:
        raise InvalidParameterError("fs: the signal's sampling rate in Hz is needed")
    sig = np.asarray(x)
    if sig.dtype != np.float32:
        sig = L.as_f64(sig, "signal")
    elif sig.ndim != 1 or not sig.flags.c_contiguous:
        sig = np.ascontiguousarray(sig.ravel() if sig.ndim == 1 else sig, dtype=np.float32)
        if sig.ndim != 1:
            raise InvalidParameterError(f"signal must be one-dimensional (got shape {sig.shape})")
    n = len(sig)
    if not math.isfinite(float(fs)):
        raise InvalidParameterError(f"fs: {fs} Hz is not finite")
    c = reb_pipeline_config_default(float(fs))
    e = c.envelope
    for attr, v in (("hp_hz", hp), ("lp_hz", lp), ("bp_hi_hz", band_hi)):
        if v is not None:
            setattr(e, attr, float(v))
    if filter_order is not None:
        if filter_order != int(filter_order):
            raise InvalidParameterError(f"filter_order: {filter_order} is not an integer (keyword filter_order)")
        e.order = e.lp_order = int(filter_order)
    if squared is not None:
        e.kind = 1 if squared else 0
    if window is not None:
        c.spectrum.window = _choice("window", window, _WINDOWS)
    if welch is not None:
        c.spectrum.welch_segment = int(welch)
    if bands is not None:
        bands = [tuple(b) for b in bands]
        if len(bands) > MAX_BANDS:
            raise InvalidParameterError(f"bands: {len(bands)} bands, at most {MAX_BANDS}")
        for k, (lo, hi) in enumerate(bands):
            c.mask.bands[k].lo_hz, c.mask.bands[k].hi_hz = float(lo), float(hi)
        c.mask.n_bands = len(bands)
    if mask_floor is not None:
        c.mask.floor_db = float(mask_floor)
    if mask_period is not None:
        c.mask.period_s = float(mask_period)
    fl = c.fault.lines
    if harmonics is not None:
        fl.harmonics = int(harmonics)
    if tol is not None:
        fl.tol_rel = float(tol)
    if order is not None and bearing is not None:
        raise InvalidParameterError("give either order or bearing/fault, not both")
    if (bearing is None) != (fault is None) and order is None:
        raise InvalidParameterError("bearing and fault go together")
    if order is not None:
        c.fault.order = float(order)
    if bearing is not None:
        from .bearing import _c_geometry, geometry
        c.fault.has_bearing = 1
        c.fault.bearing = _c_geometry(geometry(bearing))
        k = c_int(0)
        L.check(L.reb_fault_kind_parse(str(fault).encode(), byref(k)))
        c.fault.kind = k.value
    if tacho_threshold is not None:
        c.tacho.threshold = float(tacho_threshold)
    if tacho_hysteresis is not None:
        c.tacho.hysteresis = float(tacho_hysteresis)
    if tacho_ppr is not None:
        c.tacho.pulses_per_rev = int(tacho_ppr)
    c.tacho.falling = 1 if tacho_falling else 0
    o = c.order
    if spc is not None:
        o.samples_per_cycle = int(spc)
    if interp is not None:
        o.interp = _choice("interp", interp, _INTERPS)
    if map is not None:
        o.map = _choice("map", map, _MAPS)
    if antialias is not None:
        o.antialias_hz = float(antialias)
    if sharpness_band is not None:
        o.sharpness_band_order = float(sharpness_band)
    if fft_exact is not None:
        c.fft_exact = 1 if fft_exact else 0
    if threads is not None:
        c.threads = int(threads)
    flags = {"envelope": ENVELOPE, "order_signal": ORDER_SIGNAL, "marker_wave": MARKER_WAVE}
    c.arrays = 0
    for a in arrays or ():
        if a not in flags:
            raise InvalidParameterError(f"arrays: unknown series {a!r} (envelope, order_signal, marker_wave)")
        c.arrays |= flags[a]
    c.retain = 1
    if c.struct_size != sizeof(PipelineConfig):
        raise L.LibraryNotFoundError(f"rebsim: the library's reb_pipeline_config has {c.struct_size} bytes, this "
                                     f"package's {sizeof(PipelineConfig)}: library and package differ in version")

    inp = PipelineInput()
    reb_pipeline_input_init(byref(inp))
    keep = [sig]
    if sig.dtype == np.float32:
        inp.x_f32 = sig.ctypes.data_as(POINTER(c_float))
    else:
        inp.x = L.dptr(sig)
    inp.n = n
    unit_b = unit.encode() if unit else None
    inp.unit = unit_b

    def arr(name, v, same=False):
        a = _same_length(name, v, n) if same else L.as_f64(v, name)
        keep.append(a)
        return a

    if rpm is not None:
        inp.rpm = float(rpm)
    if speed is not None:
        if speed_unit not in ("hz", "rpm"):
            raise InvalidParameterError(f"speed_unit: {speed_unit!r} is not 'hz' or 'rpm'")
        sp = arr("speed", speed, True)
        if speed_unit == "rpm":
            sp = sp / 60.0
            keep.append(sp)
        inp.speed_hz = L.dptr(sp)
        inp.true_speed_hz = L.dptr(sp)
    if true_speed is not None:
        inp.true_speed_hz = L.dptr(arr("true_speed", true_speed, True))
    if markers is not None:
        m = arr("markers", markers)
        inp.marker_times_s, inp.n_marker_times = L.dptr(m), len(m)
    if marker_array is not None:
        inp.marker_array = L.dptr(arr("marker_array", marker_array, True))
    if marker_order is not None:
        inp.marker_order = float(marker_order)
    if tacho is not None:
        inp.tacho = L.dptr(arr("tacho", tacho, True))
    if impacts is not None:
        t = arr("impacts", impacts)
        inp.impact_times_s, inp.n_impacts = L.dptr(t), len(t)
    if pulse is not None:
        pa = arr("pulse", pulse.x if isinstance(pulse, Pulse) else pulse)
        inp.pulse, inp.n_pulse = L.dptr(pa), len(pa)
    if speed_from_vibration:
        tl = _tacholess_config(float(fs), n, c, order, bearing, fault, rpm_range, start_rpm, track_order, track,
                               track_harmonics, track_window, track_hop, track_speeds, track_accel, bandwidth,
                               iterations, refine_harmonics)
        keep.append(tl)
        inp.tacholess = ctypes_pointer(tl)
        described["speed_from_vibration"] = True

    p = c_void_p()
    rc = reb_pipeline_create(byref(p), byref(c))
    if rc:
        _raise(rc)
    owner = _Owner(p)
    rc = reb_pipeline_run(p, byref(inp))
    if rc:
        _raise(rc)
    out = c_void_p()
    L.check(reb_pipeline_summary_json(p, json.dumps(described).encode(), byref(out)))
    try:
        summary = json.loads(cast(out, c_char_p).value.decode())
    finally:
        reb_free(out)
    report = _report_dict(reb_pipeline_report_get(p).contents)
    tables = {}
    for i in range(reb_pipeline_table_count(p)):
        t = Table(reb_pipeline_table(p, i).contents, owner)
        tables[t.path] = t
    return Analysis(summary, report, tables)


_d = config_defaults()
analyze.__doc__ = analyze.__doc__.format(**{k: (f"{v:g}" if isinstance(v, float) else v) for k, v in _d.items()})
del _d
