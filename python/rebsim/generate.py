# SPDX-License-Identifier: GPL-3.0-or-later
"""The hybrid signal (Sec. 2 of Jablonski 2022): ``generate`` in memory, ``Synth`` streaming.

Both run the library's generation job (include/rebsim/genjob.h), the same code as ``rebsim
generate``: the same parameters give the same samples and the same meta.json dictionary.
"""
import json
import math
import os
from ctypes import byref, c_double, c_size_t, c_void_p

import numpy as np

from . import _lib as L
from .errors import InvalidParameterError

__all__ = ["generate", "Synth", "Generated", "Block", "defaults"]


def _default_params():
    p = c_void_p()
    L.check(L.reb_genjob_params_create(byref(p)))
    try:
        return json.loads(L.json_text(L.reb_genjob_params_json, p))
    finally:
        L.reb_genjob_params_destroy(p)


_DEFAULTS = _default_params()


def defaults():
    """Every generation parameter with the library's default (reb_genjob_params_init), keyed as in
    meta.json's "parameters" (a new dict)."""
    return dict(_DEFAULTS)


# Python keywords that are not meta.json keys: keyword -> (key, factor)
_ALIASES = {"duration": ("duration_s", 1.0), "fs": ("fs_hz", 1.0), "snr": ("snr_db", 1.0),
            "mode": ("pulse_mode", None), "rpm": ("shaft_hz", 1 / 60), "start_rpm": ("ramp_start_hz", 1 / 60),
            "end_rpm": ("ramp_end_hz", 1 / 60), "min_rpm": ("random_min_hz", 1 / 60),
            "max_rpm": ("random_max_hz", 1 / 60), "pulse_fs": ("pulse_fs_hz", 1.0),
            "background_fs": ("background_fs_hz", 1.0), "hold_ends": ("speed_hold_ends", None),
            "interp": ("speed_interp", None)}


def _json_value(key, v):
    """A Python value as the JSON the library takes for key (NaN/inf cannot travel in JSON)."""
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if isinstance(v, (int, np.integer)):
        v = int(v)
        return str(v) if v > 2**63 - 1 else v  # seeds above 2^63 as decimal strings (genjob.h)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if not math.isfinite(v):
            raise InvalidParameterError(f"parameters.{key}: {v} is not a finite number")
        return v
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    return v


class Block:
    """One block of a stream: samples ``start .. start + len(signal)`` (sample indices), ``signal``,
    ``marker`` (1.0 at each pulse start), ``speed`` (shaft speed in Hz), ``impacts`` (structured,
    the impacts.csv columns, of the pulses starting in this block), ``t`` (times in s)."""
    __slots__ = ("start", "signal", "marker", "speed", "impacts", "fs")

    def __init__(self, start, signal, marker, speed, impacts, fs):
        self.start, self.signal, self.marker, self.speed, self.impacts, self.fs = (start, signal, marker, speed,
                                                                                  impacts, fs)

    @property
    def t(self):
        return (self.start + np.arange(len(self.signal))) / self.fs

    def __len__(self):
        return len(self.signal)


class Generated:
    """A generated signal with its ground truth.

    signal, marker, speed: float64 arrays of ``len`` samples at ``fs`` Hz (speed = shaft speed in
    Hz at each sample; marker = 1.0 at each pulse start, else 0); impacts: numpy structured array
    with the impacts.csv columns index, t_s, start_sample, period_s, shaft_hz, amplitude; meta: the
    meta.json dictionary `rebsim generate` writes for the same parameters; pulse: the base pulse
    used (a rebsim.pulse.Pulse at fs); frf, frf_df_hz: the FRF amplitude of the full base pulse
    (Sec. 2.4) on bins k * frf_df_hz.
    """

    def __init__(self, signal, marker, speed, impacts, meta, fs, pulse, frf, frf_df_hz):
        self.signal, self.marker, self.speed, self.impacts, self.meta = signal, marker, speed, impacts, meta
        self.fs, self.pulse, self.frf, self.frf_df_hz = fs, pulse, frf, frf_df_hz

    @property
    def t(self):
        """Sample times in s."""
        return np.arange(len(self.signal)) / self.fs

    @property
    def marker_times(self):
        """Times in s of the pulse starts (the pre-generated phase markers)."""
        return self.impacts["start_sample"].astype(np.float64) / self.fs

    @property
    def summary(self):
        return self.meta["summary"]

    def __len__(self):
        return len(self.signal)

    def __repr__(self):
        s = self.meta["summary"]
        return (f"<rebsim.Generated {len(self)} samples at {self.fs:g} Hz, {s['impacts']} impacts, "
                f"mean period {s['mean_period_s']} s, pulse {self.meta['pulse']['source']}"
                f"{' SYNTHETIC' if self.meta['pulse']['synthetic'] else ''}>")


class Synth:
    """A generation job streamed in blocks of bounded memory (see ``generate`` for the parameters).

    ``for b in Synth(duration=3600).blocks(65536): ...`` yields Block objects (new arrays each
    block); ``meta`` is available once the stream has ended; ``run()`` makes the whole signal at
    once (a Synth that has not streamed yet). Blocks of any size give the same samples, bit for bit.
    """

    def __init__(self, duration=None, fs=None, speed=None, order=None, bearing=None, fault=None, jitter=None,
                 pulse=None, mode=None, amplitude=None, snr=None, seed=None, *, background=None, meta=None,
                 **params):
        self._params = self._job = None
        self._keep = []  # arrays the C inputs point to, alive until the job is created
        p = c_void_p()
        L.check(L.reb_genjob_params_create(byref(p)))
        self._params = p
        if meta is not None:
            L.check(L.reb_genjob_params_load_meta(p, L.fspath(meta)))
        keys = {}

        def put(k, v):
            if v is not None:
                keys[k] = v

        for kw, v in (("duration", duration), ("fs", fs), ("mode", mode), ("snr", snr)):
            put(_ALIASES[kw][0], v)
        put("order", order)
        put("jitter", jitter)
        put("amplitude", amplitude)
        put("seed", seed)
        for kw, v in params.items():
            if kw in _ALIASES:
                key, factor = _ALIASES[kw]
                keys[key] = v * factor if factor not in (None, 1.0) and v is not None else v
            else:
                keys[kw] = v
        inputs = L.GenjobInputs()
        self._speed(speed, keys, inputs)
        self._bearing(bearing, fault, keys)
        self._pulse(pulse, keys, inputs)
        self._background(background, keys, inputs)
        if meta is not None:  # inputs named again replace the recorded ones (not compared)
            for key in ("pulse_file", "speed_file", "background_file"):
                if key in keys:
                    L.check(L.reb_genjob_params_forget_input(p, key.encode()))
        text = json.dumps({k: _json_value(k, v) for k, v in keys.items()})
        L.check(L.reb_genjob_params_set_json(p, text.encode()))
        job = c_void_p()
        L.check(L.reb_genjob_create(byref(job), p, byref(inputs)))
        self._job = job
        self._keep = []
        self.fs = float(self.params["fs_hz"])
        self._n = int(L.reb_genjob_length(job))
        self._pos = 0
        self._imp = None

    # ---- argument forms
    def _speed(self, speed, keys, inputs):
        if speed is None:
            return
        if isinstance(speed, str):
            keys["speed_profile"] = speed
            return
        if isinstance(speed, dict):
            d = dict(speed)
            kind = d.pop("kind", None)
            if kind is not None:
                keys["speed_profile"] = kind
            for kw, v in d.items():
                key, factor = _ALIASES.get(kw, (kw, None))
                keys[key] = v * factor if factor not in (None, 1.0) else v
            return
        if isinstance(speed, (tuple, list)) and len(speed) in (2, 3):
            unit = speed[2].lower() if len(speed) == 3 else "rpm"
            if unit not in ("rpm", "hz"):
                raise InvalidParameterError(f"speed: unit '{speed[2]}' is not rpm or hz")
            t = L.as_f64(speed[0], "speed times")
            v = L.as_f64(speed[1], "speed values")
            if len(t) != len(v):
                raise InvalidParameterError(f"speed: {len(t)} times but {len(v)} speeds")
            hz = v / 60.0 if unit == "rpm" else v
            hz = np.ascontiguousarray(hz)
            keys["speed_profile"] = "file"
            self._keep += [t, hz]
            inputs.speed_t_s, inputs.speed_hz, inputs.speed_n = L.dptr(t), L.dptr(hz), len(t)
            return
        raise TypeError("speed: a kind ('constant', 'sine', 'ramp', 'random'), a dict {'kind': ..., params}, "
                        "or (t_s, values[, 'rpm'|'hz']) arrays")

    @staticmethod
    def _bearing(bearing, fault, keys):
        if isinstance(bearing, dict):
            for k in ("elements", "element_diameter", "pitch_diameter", "contact_angle_deg"):
                if k in bearing:
                    keys[k] = bearing[k]
            unknown = set(bearing) - {"elements", "element_diameter", "pitch_diameter", "contact_angle_deg"}
            if unknown:
                raise InvalidParameterError(f"bearing geometry: unknown key {sorted(unknown)[0]!r} (elements, "
                                            "element_diameter, pitch_diameter, contact_angle_deg)")
        elif bearing is not None:
            keys["bearing"] = bearing
        if fault is not None:
            keys["fault"] = fault

    def _pulse(self, pulse, keys, inputs):
        from .pulse import Pulse
        if pulse is None:
            return
        if isinstance(pulse, (str, os.PathLike)):
            keys["pulse_file"] = os.fspath(pulse)
            return
        fs_in = keys.pop("pulse_fs_hz", None)
        synthetic = False
        if isinstance(pulse, Pulse):
            fs_in = pulse.fs if fs_in is None else fs_in
            synthetic = pulse.synthetic
            pulse = pulse.x
        x = L.as_f64(pulse, "pulse")
        self._keep.append(x)
        inputs.pulse, inputs.n_pulse = L.dptr(x), len(x)
        inputs.pulse_fs_hz = float(fs_in) if fs_in is not None else 0.0
        inputs.pulse_synthetic = 1 if synthetic else 0

    def _background(self, background, keys, inputs):
        if background is None:
            return
        if isinstance(background, (str, os.PathLike)):
            keys["background_file"] = os.fspath(background)
            return
        fs_in = keys.pop("background_fs_hz", None)
        x = L.as_f64(background, "background")
        self._keep.append(x)
        inputs.background, inputs.n_background = L.dptr(x), len(x)
        inputs.background_fs_hz = float(fs_in) if fs_in is not None else 0.0

    # ---- the job
    @property
    def params(self):
        """The resolved parameters (meta.json keys; the order of a bearing filled in)."""
        return json.loads(L.json_text(L.reb_genjob_params_json, c_void_p(L.reb_genjob_params_of(self._job))))

    def __len__(self):
        return self._n

    @property
    def position(self):
        """Samples made so far."""
        return self._pos

    def _next(self, size, sig, mark, spd, imp=None):
        """One reb_genjob_next call into the given arrays; (samples made, impacts written). The
        impacts go into imp (an IMPACT_DTYPE array; its length is the capacity) or, without it,
        into a scratch buffer reused across calls and returned as a new array. A call whose impacts
        fill the buffer ends early, before the impact that does not fit; the next continues there."""
        own = imp is None
        if own:
            if self._imp is None:
                self._imp = np.empty(65536, dtype=L.IMPACT_DTYPE)
            imp = self._imp
        got, gi = c_size_t(0), c_size_t(0)
        L.check(L.reb_genjob_next(self._job, L.ptr(sig), L.ptr(mark), L.ptr(spd), size, L.ptr(imp), len(imp),
                                  byref(got), byref(gi)))
        self._pos += got.value
        return got.value, (imp[:gi.value].copy() if own else gi.value)

    def blocks(self, size=65536):
        """Iterate the rest of the stream in blocks of at most ``size`` samples (default 65536)."""
        size = int(size)
        if size < 1:
            raise InvalidParameterError(f"block size must be >= 1 sample (got {size})")
        while self._pos < self._n:
            m = min(size, self._n - self._pos)
            sig, mark, spd = L.empty_f64(m), L.empty_f64(m), L.empty_f64(m)
            start = self._pos
            got, imp = self._next(m, sig, mark, spd)
            if got == 0:
                break
            yield Block(start, sig[:got], mark[:got], spd[:got], imp, self.fs)

    def __iter__(self):
        return self.blocks()

    def run(self):
        """The whole signal at once (a Synth that has not streamed): a Generated. The library writes
        straight into the result arrays (blocks of 2^20 samples; no copy of the signal)."""
        if self._pos:
            raise InvalidParameterError("run() needs a Synth that has not streamed yet")
        n = self._n
        sig, mark, spd = L.empty_f64(n), L.empty_f64(n), L.empty_f64(n)
        imp, count = np.empty(4096, dtype=L.IMPACT_DTYPE), 0  # the impacts are written in place too
        step = 1 << 20
        while self._pos < n:
            if len(imp) - count < 1024:  # grow by doubling, copied as bytes (numpy copies records slowly)
                bigger = np.empty(2 * len(imp), dtype=L.IMPACT_DTYPE)
                bigger.view(np.uint8)[:count * imp.itemsize] = imp.view(np.uint8)[:count * imp.itemsize]
                imp = bigger
            pos = self._pos
            m = min(step, n - pos)
            got, gi = self._next(m, sig[pos:pos + m], mark[pos:pos + m], spd[pos:pos + m], imp[count:])
            count += gi
            if got == 0:
                break
        impacts = imp[:count]
        return Generated(sig, mark, spd, impacts, self.meta, self.fs, self.pulse, *self.frf())

    @property
    def meta(self):
        """meta.json as a dict (the stream must have ended)."""
        return json.loads(L.json_text(L.reb_genjob_meta_json, self._job))

    @property
    def pulse(self):
        """The base pulse at fs as given to the generator (a rebsim.pulse.Pulse, copied)."""
        from .pulse import Pulse
        n = c_size_t(0)
        p = L.reb_genjob_pulse(self._job, byref(n))
        x = np.ctypeslib.as_array(p, shape=(n.value,)).copy()
        synthetic = bool(L.reb_genjob_pulse_synthetic(self._job))
        return Pulse(x, self.fs, synthetic=synthetic,
                     source="builtin" if synthetic else "given")

    def frf(self):
        """(amplitude, df_hz): the FRF of the full base pulse (synth.h scaling), copied."""
        nb, df = c_size_t(0), c_double(0)
        p = L.reb_synth_frf(L.reb_genjob_synth(self._job), byref(nb), byref(df))
        if not p or nb.value == 0:
            return np.empty(0), df.value
        return np.ctypeslib.as_array(p, shape=(nb.value,)).copy(), df.value

    def close(self):
        if self._job:
            L.reb_genjob_destroy(self._job)
            self._job = None
        if self._params:
            L.reb_genjob_params_destroy(self._params)
            self._params = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown
            pass


def generate(duration=None, fs=None, speed=None, order=None, bearing=None, fault=None, jitter=None, pulse=None,
             mode=None, amplitude=None, snr=None, seed=None, *, background=None, meta=None, **params):
    """Generate a hybrid bearing-fault signal with its ground truth, in memory (Sec. 2).

    Every parameter left at None takes the library's default (reb_genjob_params_init, the same as
    `rebsim generate`'s; ``rebsim.generate_defaults()`` lists them): the paper's reference case.

    duration : float, s            signal length [{duration_s}]
    fs : float, Hz                 sampling rate [{fs_hz}]
    speed :                        shaft-speed profile [{speed_profile}]: a kind 'constant', 'sine',
                                   'ramp' or 'random' with its keywords below; a dict
                                   {{'kind': 'sine', 'rpm': 1200, ...}}; or arrays (t_s, rpm) or
                                   (t_s, values, 'hz') of a measured profile (interpolated,
                                   ``interp='monotone'|'linear'``, ``hold_ends=True`` to hold the
                                   end values)
    rpm / shaft_hz : rpm / Hz      nominal (constant, sine) or mean (random) speed [{shaft_hz} Hz]
    fm_amp_hz, fm_rate_hz : Hz     sine: FM amplitude and rate [{fm_amp_hz}, {fm_rate_hz}]
    fm_phase_rad : rad             sine: modulation phase at t = 0 [{fm_phase_rad}]
    start_rpm, end_rpm : rpm       ramp: speeds before and after (or ramp_start_hz, ramp_end_hz in Hz)
    ramp_start_s, ramp_s : s       ramp: start and length, 0 = to the end [{ramp_start_s}, {ramp_s}]
    min_rpm, max_rpm : rpm         random: range (or random_min_hz, random_max_hz in Hz)
    random_bw_hz : Hz              random: highest fluctuation frequency [{random_bw_hz}]
    random_seed : int              random: seed [{random_seed}]
    order : float                  characteristic order, impacts per shaft revolution [{order}]
    bearing, fault :               a catalogue name ('6205', see rebsim.bearing.catalogue()) or a
                                   geometry dict (elements, element_diameter, pitch_diameter,
                                   contact_angle_deg), with fault 'outer', 'inner', 'ball', 'ball2'
                                   or 'cage': the order (and the cage order) from the bearing
    jitter : float                 relative std of each impact interval, 0 <= jitter < 1 [{jitter}]
    start_phase : float            fraction of an interval before the first impact [{start_phase}]
    seed : int                     jitter seed [{seed}]
    pulse :                        base pulse: None = the built-in SYNTHETIC stand-in (labelled so in
                                   meta); a file path (any format rebsim reads; ``pulse_fs``,
                                   ``pulse_variable``, ``pulse_start_s``, ``pulse_length_s``,
                                   ``pulse_remove_dc`` as for `rebsim generate --pulse`); an array
                                   (at ``pulse_fs`` Hz, default fs) or a rebsim.pulse.Pulse;
                                   resampled to fs when the rates differ
    mode : str                     'paper' (pulse trimmed to its period) or 'overlap' [{pulse_mode}]
    amplitude : str                'frf' (FRF at the shaft speed), 'none', 'power' [{amplitude}];
                                   amp_power [{amp_power}]
    load_zone_depth, cage_mod_depth, cage_order, amp_scatter : modulations [{load_zone_depth},
                                   {cage_mod_depth}, {cage_order}, {amp_scatter}]
    snr : float, dB                Gaussian noise at this SNR; None = no noise; noise_seed [{noise_seed}]
    background :                   a recording added times background_gain [{background_gain}]: a
                                   path, or an array at ``background_fs`` Hz (default fs)
    meta : path                    reproduce a run from its meta.json (the other arguments override
                                   it; input files must be unchanged: their SHA-256 is compared)
    **params                       any other key of meta.json's "parameters"

    Returns a Generated: signal, marker, speed (float64 numpy arrays), impacts (structured array
    with the impacts.csv columns), meta (the meta.json dict), pulse, frf. Raises a RebsimError
    subclass (InvalidParameterError is a ValueError) with the library's message, which names the
    meta.json key of the bad parameter.
    """
    with Synth(duration, fs, speed, order, bearing, fault, jitter, pulse, mode, amplitude, snr, seed,
               background=background, meta=meta, **params) as s:
        return s.run()


def _shown(v):
    return "none" if v is None else f"{v:g}" if isinstance(v, float) else str(v)


generate.__doc__ = generate.__doc__.format(**{k: _shown(v) for k, v in _DEFAULTS.items()})
