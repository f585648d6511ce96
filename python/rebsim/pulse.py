# SPDX-License-Identifier: GPL-3.0-or-later
"""The base pulse (Sec. 2.2): the built-in SYNTHETIC stand-in, selection of a hammer hit from a
recording, and inspection of a pulse at several trimmed lengths (include/rebsim/pulse.h).

Defaults are the library's (reb_pulse_select_config_default, reb_pulse_inspect_config_default).
"""
from ctypes import byref, c_double, c_int

import numpy as np

from . import _lib as L
from .errors import InvalidParameterError

__all__ = ["Pulse", "builtin", "builtin_label", "select", "inspect", "decay_time", "Selection", "Inspection"]

#: numpy dtype of a hit (reb_hit), the columns of `rebsim pulse select --json`
HIT_DTYPE = np.dtype([("onset", np.uintp), ("onset_s", np.float64), ("end", np.uintp), ("peak", np.float64),
                      ("fraction", np.float64), ("saturated", np.bool_), ("longest_flat", np.uintp),
                      ("at_rail", np.uintp), ("decay_s", np.float64), ("decayed", np.bool_),
                      ("distinct", np.uintp)])
#: numpy dtype of a resonance found by inspect
RESONANCE_DTYPE = np.dtype([("freq_hz", np.float64), ("amplitude", np.float64), ("level_db", np.float64),
                            ("agrees", np.bool_)])


def builtin_label():
    """The label every output of the built-in pulse carries ("synthetic built-in stand-in pulse (not a
    measurement): ...")."""
    return L.reb_pulse_builtin_label().decode()


class Pulse:
    """A base pulse: ``x`` (float64 samples), ``fs`` (Hz), ``synthetic`` (True for the built-in
    stand-in, which is NOT a measurement), ``label`` (the SYNTHETIC label, or None), ``source``
    ('builtin', 'selected', 'file', 'given'), ``meta`` (a dict of where it came from). Arrays
    accept it (``np.asarray(p)``) and ``rebsim.generate(pulse=p)`` takes it with its rate."""

    def __init__(self, x, fs, synthetic=False, source="given", meta=None):
        self.x = np.asarray(x, dtype=np.float64)
        self.fs = float(fs)
        self.synthetic = bool(synthetic)
        self.label = builtin_label() if synthetic else None
        self.source = source
        self.meta = dict(meta or {})
        self.meta.setdefault("synthetic", self.synthetic)
        if synthetic:
            self.meta.setdefault("label", self.label)

    def __array__(self, dtype=None):
        return self.x if dtype is None else self.x.astype(dtype)

    def __len__(self):
        return len(self.x)

    @property
    def length_s(self):
        return len(self.x) / self.fs

    @property
    def t(self):
        return np.arange(len(self.x)) / self.fs

    def __repr__(self):
        what = "SYNTHETIC built-in pulse (not a measurement)" if self.synthetic else f"{self.source} pulse"
        return f"<rebsim.pulse.Pulse {what}: {len(self.x)} samples at {self.fs:g} Hz ({self.length_s:g} s)>"


def _default_fs():
    from .generate import _DEFAULTS
    return float(_DEFAULTS["fs_hz"])


def builtin(fs=None):
    """The built-in SYNTHETIC stand-in pulse at ``fs`` Hz (default {fs} Hz, the reference case's):
    six damped modes (1.85 kHz dominant) hit by a 0.1 ms half-sine, 0.5 s, 50 g peak, as a 24-bit
    ADC of +/-55 g would record it. NOT a measurement: labelled SYNTHETIC (``Pulse.synthetic``,
    ``Pulse.label``) and so in every meta.json it reaches. Written by the library straight into the
    returned array."""
    fs = _default_fs() if fs is None else float(fs)
    n = L.reb_pulse_builtin_length(fs)
    x = np.empty(max(n, 1))
    L.check(L.reb_pulse_builtin_fill(fs, L.ptr(x), n), "fs")
    return Pulse(x[:n], fs, synthetic=True, source="builtin", meta={"source": "builtin", "fs_hz": fs})


builtin.__doc__ = builtin.__doc__.replace("{fs}", "%g" % _default_fs())


def decay_time(x, fs=None, noise_rms=0.0, window_s=None, drop_db=None, noise_factor=None):
    """Decay time in s of a pulse (reb_pulse_decay_time): the centre of the first RMS window
    (``window_s`` [{window_s}] s) after which the envelope stays ``drop_db`` [{drop_db}] dB below its
    maximum (and above ``noise_factor`` [{noise_factor}] x ``noise_rms``). Returns (decay_s, decayed):
    decayed False when the pulse has not decayed within the record."""
    x, fs = _samples(x, fs, "x")
    c = L.reb_decay_config_default()
    for name, v in (("window_s", window_s), ("drop_db", drop_db), ("noise_factor", noise_factor)):
        if v is not None:
            setattr(c, name, float(v))
    d, ok = c_double(0), c_int(0)
    L.check(L.reb_pulse_decay_time(L.ptr(x), len(x), fs, float(noise_rms), byref(c), byref(d), byref(ok)))
    return d.value, bool(ok.value)


_dc = L.reb_decay_config_default()
decay_time.__doc__ = decay_time.__doc__.format(window_s=_dc.window_s, drop_db=_dc.drop_db,
                                               noise_factor=_dc.noise_factor)


def _samples(x, fs, name, variable=None, channel=None):
    """(float64 array, fs) from a Pulse, a path (read with rebsim.read) or an array with fs."""
    if isinstance(x, Pulse):
        return x.x, x.fs if fs is None else float(fs)
    if isinstance(x, (str, bytes)) or hasattr(x, "__fspath__"):
        from .io import read
        s = read(x, variable=variable, channel=channel, fs=fs)
        return s.x, s.fs
    if fs is None:
        raise InvalidParameterError(f"{name}: samples given without their rate: give fs")
    return L.as_f64(x, name), float(fs)


class Selection:
    """What ``select`` found: ``pulse`` (a Pulse), ``hits`` (structured array, HIT_DTYPE, time
    order), ``chosen`` (index into hits), ``stats`` (dict: dc, noise_rms, range, rail_hi, rail_lo,
    rail_hi_count, rail_lo_count, starts_in_hit), ``full_scale`` (the range used, 0 = unknown),
    ``start_s`` (time in the recording of the pulse's first sample), ``h1_hits`` (hits averaged
    into an H1 response; 0 without force)."""

    def __init__(self, pulse, hits, chosen, stats, full_scale, start_s, h1_hits):
        self.pulse, self.hits, self.chosen, self.stats = pulse, hits, chosen, stats
        self.full_scale, self.start_s, self.h1_hits = full_scale, start_s, h1_hits

    @property
    def hit(self):
        """The chosen hit (a numpy record)."""
        return self.hits[self.chosen]

    def __repr__(self):
        return (f"<rebsim.pulse.Selection hit {self.chosen + 1} of {len(self.hits)} at "
                f"{self.hit['onset_s']:.5f} s, {100 * self.hit['fraction']:.1f} % of the range, "
                f"pulse {len(self.pulse)} samples>")


def select(recording, fs=None, *, channel=None, variable=None, force=None, full_scale=None, adc_bits=None,
           threshold_db=None, refractory_s=None, pre_trigger_s=None, length_s=None, keep_dc=None, exp_end=None):
    """Select the base pulse from a hammer recording (`rebsim pulse select`, Sec. 2.2): find every
    hit, rate it, choose the one covering the largest fraction of the range without saturating and
    cut it.

    recording : path or array      a file rebsim reads (``fs``, ``channel``, ``variable`` as for
                                   rebsim.read) or samples at ``fs`` Hz
    force : path or array          the hammer's force channel (same length and rate): the pulse is
                                   then the H1 impulse response over every unsaturated hit
    full_scale : float             ADC range +/- full_scale in the unit of the samples [unknown:
                                   relative to the largest |x|, saturation by flat tops and rails]
    adc_bits : int                 the samples are N-bit ADC codes (2..32), instead of full_scale
    threshold_db : dB              onset: envelope above the noise floor by this [{threshold_db}]
    refractory_s : s               no new onset within this time after one [{refractory_s}]
    pre_trigger_s : s              kept before the onset [{pre_trigger_s}]
    length_s : s                   pulse length; 0 = to the hit's decay time [{length_s}]
    keep_dc : bool                 keep the recording's DC (default: subtract its median)
    exp_end : float                exponential window down to this at the last sample, (0, 1]
                                   [{exp_end}: none]

    Returns a Selection. Raises NoDataError when no hit is found or every hit is saturated,
    RangeError when the recording (or the next hit) ends before the requested length.
    """
    x, rate = _samples(recording, fs, "recording", variable, channel)
    c = L.reb_pulse_select_config_default(rate)
    if full_scale is not None:
        c.hits.full_scale = float(full_scale)
    for name, v in (("threshold_db", threshold_db), ("refractory_s", refractory_s)):
        if v is not None:
            setattr(c.hits, name, float(v))
    for name, v in (("pre_trigger_s", pre_trigger_s), ("length_s", length_s), ("exp_end", exp_end)):
        if v is not None:
            setattr(c, name, float(v))
    if adc_bits is not None:
        if not 2 <= int(adc_bits) <= 32:
            raise InvalidParameterError(f"adc_bits {adc_bits} outside 2 .. 32")
        c.adc_bits = int(adc_bits)
    if keep_dc is not None:
        c.keep_dc = 1 if keep_dc else 0
    f = None
    if force is not None:
        f, frate = _samples(force, rate if not isinstance(force, (str, bytes)) else fs, "force", variable, channel)
        if len(f) != len(x) or frate != rate:
            raise InvalidParameterError(f"force: {len(f)} samples at {frate:g} Hz, the recording has {len(x)} at "
                                        f"{rate:g} Hz")
    s = L.PulseSelection()
    L.check(L.reb_pulse_select(L.ptr(x), len(x), L.ptr(f) if f is not None else None, byref(c), byref(s)))
    try:
        hits = np.empty(s.n_hits, dtype=HIT_DTYPE)
        for i in range(s.n_hits):
            h = s.hits[i]
            hits[i] = tuple(getattr(h, name) for name, _ in L.Hit._fields_)
        pulse = np.ctypeslib.as_array(s.pulse, shape=(s.n_pulse,)).copy()
        st = {name: getattr(s.stats, name) for name, _ in L.RecordingStats._fields_}
        st["starts_in_hit"] = bool(st["starts_in_hit"])
        chosen = int(s.chosen)
        meta = {"source": "selected", "recording": str(recording) if isinstance(recording, str) else None,
                "hit": chosen + 1, "onset_s": float(hits[chosen]["onset_s"]), "start_s": s.start_s,
                "h1": force is not None, "fraction": float(hits[chosen]["fraction"])}
        return Selection(Pulse(pulse, rate, source="selected", meta=meta), hits, chosen, st, s.full_scale,
                         s.start_s, int(s.h1_hits))
    finally:
        L.reb_pulse_selection_free(byref(s))


_sc = L.reb_pulse_select_config_default(1.0)
select.__doc__ = select.__doc__.format(threshold_db=_sc.hits.threshold_db, refractory_s=_sc.hits.refractory_s,
                                       pre_trigger_s=_sc.pre_trigger_s, length_s=_sc.length_s, exp_end=_sc.exp_end)


class Trim:
    """One trimmed length of ``inspect``: length_s, samples, resolution_hz, max_characteristic_hz
    (1/length), x (the trimmed pulse as analysed: DC removed, windowed), resonances (structured:
    freq_hz, amplitude, level_db, agrees), n_agree."""

    def __init__(self, t):
        self.length_s, self.samples, self.resolution_hz = t.length_s, int(t.samples), t.resolution_hz
        self.max_characteristic_hz = t.max_characteristic_hz
        self.x = np.ctypeslib.as_array(t.x, shape=(t.samples,)).copy()
        self.resonances = np.empty(t.n_resonances, dtype=RESONANCE_DTYPE)
        for i in range(t.n_resonances):
            r = t.resonances[i]
            self.resonances[i] = (r.freq_hz, r.amplitude, r.level_db, bool(t.agrees[i]))
        self.n_agree = int(t.n_agree)

    def __repr__(self):
        return (f"<Trim {self.length_s:g} s: {self.samples} samples, {self.resolution_hz:g} Hz bins, "
                f"{len(self.resonances)} resonances ({self.n_agree} agree)>")


class Inspection:
    """``trims`` (a Trim per length, in the order given), ``reference`` (index of the longest)."""

    def __init__(self, trims, reference, fs):
        self.trims, self.reference, self.fs = trims, reference, fs

    def __iter__(self):
        return iter(self.trims)

    def __len__(self):
        return len(self.trims)

    def __getitem__(self, i):
        return self.trims[i]


def inspect(pulse, fs=None, *, lengths=None, max_peaks=None, half_width_hz=None, floor_db=None, exp_end=None,
            channel=None, variable=None):
    """Resonances of a pulse trimmed to several lengths (`rebsim pulse inspect`, Sec. 2.2, Fig. 6).

    pulse : Pulse, path or array   (an array needs fs)
    lengths : list of s            trimmed lengths [{lengths}]
    max_peaks : int                resonances per length [{max_peaks}]
    half_width_hz : Hz             a resonance is the largest bin within +/- this [{half_width_hz}]
    floor_db : dB                  ignore peaks more than this below the strongest [{floor_db}]
    exp_end : float                exponential window to this level over each length [{exp_end}: none]

    Each length's resonances agree when within max(its resolution, the longest's) of one of the
    longest length's. Returns an Inspection.
    """
    x, rate = _samples(pulse, fs, "pulse", variable, channel)
    c = L.reb_pulse_inspect_config_default()
    keep = None
    if lengths is not None:
        keep = L.as_f64(np.atleast_1d(lengths), "lengths")
        c.lengths_s, c.n_lengths = L.dptr(keep), len(keep)
    if max_peaks is not None:
        c.max_peaks = int(max_peaks)
    for name, v in (("half_width_hz", half_width_hz), ("floor_db", floor_db), ("exp_end", exp_end)):
        if v is not None:
            setattr(c, name, float(v))
    r = L.PulseInspection()
    L.check(L.reb_pulse_inspect(L.ptr(x), len(x), rate, byref(c), byref(r)))
    try:
        trims = [Trim(r.trims[i]) for i in range(r.n_trims)]
        return Inspection(trims, int(r.reference), rate)
    finally:
        L.reb_pulse_inspection_free(byref(r))


_ic = L.reb_pulse_inspect_config_default()
inspect.__doc__ = inspect.__doc__.format(lengths=[_ic.lengths_s[i] for i in range(_ic.n_lengths)],
                                         max_peaks=_ic.max_peaks, half_width_hz=_ic.half_width_hz,
                                         floor_db=_ic.floor_db, exp_end=_ic.exp_end)
