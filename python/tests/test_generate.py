# SPDX-License-Identifier: GPL-3.0-or-later
"""rebsim.generate and rebsim.Synth: the reference case's numbers, equality with `rebsim generate`'s
files (meta.json as a dict, signal/marker/speed and impacts.csv exactly), streaming, arrays as
inputs, reproduction from meta.json, and every error path with its class and message."""
import json
import os

import numpy as np
import pytest

import rebsim
from conftest import load_json


def read_csv_column(path):
    """A one-column CSV of rebsim (shortest round-trip text: reads back to the same doubles)."""
    return np.loadtxt(path, delimiter=",", skiprows=1, dtype=np.float64)


def read_impacts_csv(path):
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None)


def test_reference_case_numbers():
    g = rebsim.generate()
    assert len(g) == 25000 and g.fs == 25000.0
    assert len(g.impacts) == 82
    assert g.meta["summary"]["impacts"] == 82
    # mean period 0.0123 s (the paper's), finite periods only
    per = g.impacts["period_s"][np.isfinite(g.impacts["period_s"])]
    assert abs(per.mean() - 0.0123) < 1e-4
    assert g.meta["summary"]["mean_period_s"] == pytest.approx(per.mean(), rel=1e-15)
    # the marker is 1 exactly at each pulse start, 0 elsewhere
    assert np.array_equal(np.flatnonzero(g.marker), g.impacts["start_sample"].astype(np.int64))
    assert set(np.unique(g.marker)) == {0.0, 1.0}
    # speed: 1000 rpm +/- 5.5 Hz at 1 Hz
    assert g.speed[0] == pytest.approx(1000 / 60, rel=1e-12)
    assert g.speed.max() == pytest.approx(1000 / 60 + 5.5, rel=1e-6)
    # the built-in pulse is labelled SYNTHETIC
    assert g.meta["pulse"]["synthetic"] is True and g.pulse.synthetic
    assert g.meta["pulse"]["label"].startswith("synthetic built-in stand-in pulse (not a measurement)")
    assert g.frf_df_hz == pytest.approx(2.0) and len(g.frf) == 12500 // 2 + 1


def test_defaults_come_from_the_library(run_cli, tmp):
    d = rebsim.generate_defaults()
    # the CLI's meta.json for no options holds the same parameters
    run_cli("generate", "-o", tmp / "d", "--quiet")
    assert load_json(tmp / "d" / "meta.json")["parameters"] == d
    assert d["fs_hz"] == 25000 and d["order"] == 4.88 and d["snr_db"] is None
    assert "[25000]" in rebsim.generate.__doc__ and "[4.88]" in rebsim.generate.__doc__


CASES = [
    ({}, []),
    ({"duration": 0.3, "bearing": "6205", "fault": "inner", "load_zone_depth": 0.5, "snr": 12.5, "seed": 7},
     ["--duration", 0.3, "--bearing", "6205", "--fault", "inner", "--load-zone", 0.5, "--snr", 12.5, "--seed", 7]),
    ({"duration": 0.25, "bearing": {"elements": 9, "element_diameter": 0.3126, "pitch_diameter": 1.537},
      "fault": "ball", "cage_mod_depth": 0.3, "mode": "overlap"},
     ["--duration", 0.25, "--elements", 9, "--element-diameter", 0.3126, "--pitch-diameter", 1.537, "--fault",
      "ball", "--cage-mod", 0.3, "--mode", "overlap"]),
    ({"duration": 0.4, "speed": "ramp", "start_rpm": 600, "end_rpm": 1500, "amplitude": "power", "amp_power": 2,
      "seed": 18446744073709551615},
     ["--duration", 0.4, "--speed", "ramp", "--start-rpm", 600, "--end-rpm", 1500, "--amplitude", "power",
      "--amp-power", 2, "--seed", 18446744073709551615]),
    ({"duration": 0.5, "speed": {"kind": "random", "rpm": 900, "min_rpm": 700, "max_rpm": 1100}, "jitter": 0.05},
     ["--duration", 0.5, "--speed", "random", "--rpm", 900, "--min-rpm", 700, "--max-rpm", 1100, "--jitter", 0.05]),
]


@pytest.mark.parametrize("kw,args", CASES)
def test_equal_to_the_cli_files(run_cli, tmp, kw, args):
    """meta.json equal as a dict; signal, marker, speed and impacts equal to the CSV files exactly."""
    run_cli("generate", "-o", tmp / "c", "--format", "csv", "--quiet", *args)
    g = rebsim.generate(format="csv", **kw)
    meta = load_json(tmp / "c" / "meta.json")
    assert g.meta == meta
    for name, arr in (("signal", g.signal), ("marker", g.marker), ("speed", g.speed)):
        assert np.array_equal(read_csv_column(tmp / "c" / f"{name}.csv"), arr), name
    imp = read_impacts_csv(tmp / "c" / "impacts.csv")
    assert len(imp) == len(g.impacts)
    for col in ("index", "t_s", "start_sample", "shaft_hz", "amplitude"):
        assert np.array_equal(imp[col], g.impacts[col]), col
    per_c, per_p = imp["period_s"], g.impacts["period_s"]
    assert np.array_equal(np.isnan(per_c), np.isnan(per_p))
    assert np.array_equal(per_c[~np.isnan(per_c)], per_p[~np.isnan(per_p)])


def test_wav_meta_equal_and_float32_samples(run_cli, tmp):
    """The default format: meta.json equal; the WAV holds the float32 of every sample."""
    run_cli("generate", "-o", tmp / "w", "--quiet")
    g = rebsim.generate()
    assert g.meta == load_json(tmp / "w" / "meta.json")
    x, fs = rebsim.read(tmp / "w" / "signal.wav")
    assert fs == 25000 and np.array_equal(x, g.signal.astype(np.float32).astype(np.float64))


def test_files_as_inputs_equal_to_the_cli(run_cli, tmp):
    """Pulse, speed and background files through Python and through the program: the same meta.json
    (paths, sizes, SHA-256) and the same samples."""
    run_cli("generate", "-o", tmp / "ref", "--quiet", "--format", "csv", "--duration", 0.5)
    (tmp / "speed.csv").write_text("t_s,rpm\n0,900\n0.25,1000\n0.5,1100\n")
    pulse, bg = tmp / "ref" / "signal.csv", tmp / "ref" / "marker.csv"
    args = ["--duration", 0.5, "--pulse", pulse, "--pulse-fs", 25000, "--pulse-length", 0.2, "--speed-file",
            tmp / "speed.csv", "--background", bg, "--background-fs", 25000, "--background-gain", 0.1]
    run_cli("generate", "-o", tmp / "c", "--format", "csv", "--quiet", *args)
    g = rebsim.generate(duration=0.5, pulse=str(pulse), pulse_fs=25000, pulse_length_s=0.2,
                        speed_file=str(tmp / "speed.csv"), speed="file", background=str(bg), background_fs=25000,
                        background_gain=0.1, format="csv")
    meta = load_json(tmp / "c" / "meta.json")
    assert g.meta == meta
    assert set(meta["inputs"]) == {"pulse_file", "speed_file", "background_file"}
    assert np.array_equal(read_csv_column(tmp / "c" / "signal.csv"), g.signal)


def test_arrays_as_inputs_equal_files(tmp):
    """A pulse, a speed profile and a background given as arrays give the samples the same data
    give as files; meta.json records the arrays (samples, SHA-256 of their float64 bytes)."""
    t = np.array([0.0, 0.3, 0.6, 1.0])
    rpm = np.array([800.0, 1000.0, 1200.0, 1000.0])
    p = rebsim.pulse.builtin()
    pulse = p.x[:4000] * np.hanning(8000)[4000:]
    bg = 0.01 * np.sin(np.arange(7000) * 0.013)
    (tmp / "speed.csv").write_text("t_s,rpm\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(t, rpm)))
    np.save(tmp / "pulse.npy", pulse)
    np.save(tmp / "bg.npy", bg)
    a = rebsim.generate(speed=(t, rpm), pulse=pulse, background=bg, background_gain=0.3)
    f = rebsim.generate(speed="file", speed_file=tmp / "speed.csv", pulse=tmp / "pulse.npy",
                        pulse_fs=25000, background=tmp / "bg.npy", background_fs=25000, background_gain=0.3)
    assert np.array_equal(a.signal, f.signal) and np.array_equal(a.speed, f.speed)
    assert a.impacts.tobytes() == f.impacts.tobytes()  # bit for bit (the last period may be NaN)
    inp = a.meta["inputs"]
    assert inp["pulse_array"]["samples"] == 4000 and inp["speed_array"]["rows"] == 4
    import hashlib
    assert inp["pulse_array"]["sha256"] == hashlib.sha256(pulse.astype("<f8").tobytes()).hexdigest()
    assert inp["speed_array"]["sha256"] == hashlib.sha256(
        np.concatenate([t, rpm / 60]).astype("<f8").tobytes()).hexdigest()
    assert a.meta["pulse"]["source"] == "array" and a.meta["pulse"]["synthetic"] is False
    assert a.meta["parameters"]["speed_profile"] == "file" and a.meta["parameters"]["speed_file"] is None
    # speeds in Hz
    h = rebsim.generate(speed=(t, rpm / 60, "hz"), pulse=pulse, background=bg, background_gain=0.3)
    assert np.array_equal(h.signal, a.signal)


def test_builtin_pulse_object_keeps_its_label():
    """The built-in pulse passed as an object (even at another rate, resampled) stays SYNTHETIC."""
    g = rebsim.generate(duration=0.2, pulse=rebsim.pulse.builtin(50000))
    assert g.meta["pulse"]["synthetic"] is True and g.meta["pulse"]["source"] == "array"
    assert g.meta["pulse"]["samples"] == 12500
    assert "label" in g.meta["pulse"]


def test_synth_blocks_equal_generate():
    ref = rebsim.generate(duration=2.0, snr=10, amp_scatter=0.1)
    s = rebsim.Synth(duration=2.0, snr=10, amp_scatter=0.1)
    assert len(s) == len(ref)
    parts = list(s.blocks(7777))
    assert parts[0].start == 0 and parts[1].start == 7777
    assert np.array_equal(np.concatenate([b.signal for b in parts]), ref.signal)
    assert np.array_equal(np.concatenate([b.marker for b in parts]), ref.marker)
    assert np.array_equal(np.concatenate([b.speed for b in parts]), ref.speed)
    assert np.concatenate([b.impacts for b in parts]).tobytes() == ref.impacts.tobytes()
    assert s.meta == ref.meta
    assert s.position == len(ref)
    with pytest.raises(rebsim.InvalidParameterError, match="run\\(\\) needs a Synth that has not streamed"):
        s.run()
    s.close()


def test_synth_meta_needs_the_whole_stream():
    s = rebsim.Synth(duration=1.0)
    next(iter(s.blocks(1000)))
    with pytest.raises(rebsim.InvalidParameterError, match="needs the whole stream \\(1000 of 25000"):
        s.meta


def test_long_stream_bounded_memory():
    """An hour streamed: blocks are dropped as they go (the result is never held)."""
    import resource
    s = rebsim.Synth(duration=3600.0)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    n = 0
    imp = 0
    for b in s.blocks(1 << 18):
        n += len(b)
        imp += len(b.impacts)
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert n == 90_000_000 and s.meta["summary"]["impacts"] == imp
    # the hour would be 2.16 GB held as three float64 arrays; AddressSanitizer's quarantine keeps up to
    # 256 MB of freed blocks in the sanitizer build
    limit = 200e6 + (300e6 if os.environ.get("REB_SANITIZE") else 0)
    assert (after - before) * 1024 < limit


def test_reproduce_from_meta(tmp, run_cli):
    (tmp / "speed.csv").write_text("t_s,rpm\n0,900\n1,1100\n")
    run_cli("generate", "-o", tmp / "r", "--format", "csv", "--quiet", "--speed-file", tmp / "speed.csv",
            "--seed", 11)
    again = rebsim.generate(meta=tmp / "r" / "meta.json")
    assert again.meta == load_json(tmp / "r" / "meta.json")
    assert np.array_equal(read_csv_column(tmp / "r" / "signal.csv"), again.signal)
    # an override wins; a changed input file is refused, naming it; named again it is accepted
    other = rebsim.generate(meta=tmp / "r" / "meta.json", seed=12)
    assert other.meta["parameters"]["seed"] == 12 and not np.array_equal(other.signal, again.signal)
    (tmp / "speed.csv").write_text("t_s,rpm\n0,900\n1,1101\n")
    with pytest.raises(rebsim.InvalidParameterError, match="speed file '.*speed.csv' has changed since meta.json"):
        rebsim.generate(meta=tmp / "r" / "meta.json")
    g = rebsim.generate(meta=tmp / "r" / "meta.json", speed_file=tmp / "speed.csv")
    assert g.meta["inputs"]["speed_file"]["bytes"] == len("t_s,rpm\n0,900\n1,1101\n")


ERRORS = [
    (dict(fs=0), rebsim.InvalidParameterError, "fs_hz must be finite and > 0"),
    (dict(duration=-1), rebsim.InvalidParameterError, "duration_s must be finite and > 0"),
    (dict(jitter=1.0), rebsim.InvalidParameterError, "jitter must satisfy 0 <= jitter < 1"),
    (dict(jitter=float("nan")), rebsim.InvalidParameterError, "parameters.jitter: nan is not a finite number"),
    (dict(order=-4.88), rebsim.InvalidParameterError, "order must be finite and > 0"),
    (dict(speed="warp"), rebsim.InvalidParameterError, "parameters.speed_profile: unknown value"),
    (dict(mode="sometimes"), rebsim.InvalidParameterError, "parameters.pulse_mode: unknown value"),
    (dict(frobnicate=3), rebsim.InvalidParameterError, "parameters.frobnicate: unknown key"),
    (dict(seed=-1), rebsim.InvalidParameterError, "parameters.seed: must be a non-negative integer"),
    (dict(fault="inner"), rebsim.InvalidParameterError, "fault needs bearing or a geometry"),
    (dict(bearing="6205"), rebsim.InvalidParameterError, "bearing needs fault"),
    (dict(bearing="nosuch", fault="outer"), rebsim.NoDataError, "'nosuch' is not in the catalogue"),
    (dict(bearing="6205", fault="hub"), rebsim.InvalidParameterError, "unknown fault kind 'hub'"),
    (dict(bearing={"elements": 9, "element_diameter": 2, "pitch_diameter": 1}, fault="outer"),
     rebsim.InvalidParameterError, "element diameter 2 must be smaller than pitch diameter 1"),
    (dict(speed="file"), rebsim.InvalidParameterError, "speed_profile file needs speed_file"),
    (dict(pulse_start_s=0.1), rebsim.InvalidParameterError, "need pulse_file"),
    (dict(pulse="/nonexistent/pulse.wav"), rebsim.FileError, "cannot open '/nonexistent/pulse.wav'"),
    (dict(fs=1e7), rebsim.InvalidParameterError, "built-in pulse: fs 1e\\+07 Hz is outside 1600"),
    (dict(fm_amp_hz=20), rebsim.InvalidParameterError, "fm_amp_hz"),
    (dict(order=1e9, duration=0.01), rebsim.InvalidParameterError,
     "order 1e\\+09 x the highest shaft speed 1330 rpm \\(shaft_hz \\+ fm_amp_hz\\) = .* above fs_hz / 2"),
    (dict(speed=([0.0, 1.0], [1e9, 1e9])), rebsim.InvalidParameterError, "1e\\+09 rpm \\(the speed rows\\)"),
    (dict(snr=float("inf")), rebsim.InvalidParameterError, "parameters.snr_db: inf is not a finite number"),
    (dict(speed=(np.array([0.0, 1.0]), np.array([1000.0, -5.0]))), rebsim.InvalidParameterError,
     "speed table row 1 \\(0-based\\): speed -0.0833333"),
    (dict(speed=(np.array([0.0, 0.5]), np.array([1000.0, 1000.0]))), rebsim.RangeError, "span"),
    (dict(speed=([0.0, 1.0], [1000.0])), rebsim.InvalidParameterError, "2 times but 1 speeds"),
    (dict(speed=([0.0, 1.0], [1000.0, 1000], "rad/s")), rebsim.InvalidParameterError, "unit 'rad/s'"),
    (dict(pulse=np.array([1.0, np.nan, 0.0])), rebsim.InvalidParameterError, "base pulse sample 1 is not finite"),
    (dict(pulse=np.zeros(0)), rebsim.InvalidParameterError, "pulse: no samples given"),
    (dict(background=np.array([0.0, np.inf])), rebsim.InvalidParameterError, "background sample 1 is not finite"),
    (dict(bearing={"elements": 9, "diameter": 1}), rebsim.InvalidParameterError, "unknown key 'diameter'"),
]


@pytest.mark.parametrize("kw,cls,msg", ERRORS)
def test_errors(kw, cls, msg):
    with pytest.raises(cls, match=msg) as e:
        rebsim.generate(**kw)
    assert isinstance(e.value, rebsim.RebsimError) and e.value.code == cls.code < 0
    assert "\n" not in str(e.value)


def test_speed_type_error():
    with pytest.raises(TypeError, match="speed: a kind"):
        rebsim.generate(speed=42)


def test_gil_is_released_during_library_calls():
    """ctypes.CDLL releases the GIL: another Python thread runs while one long C call works (one
    block of a 10-minute signal, a single reb_genjob_next call)."""
    import ctypes
    import threading
    from rebsim import _lib
    assert isinstance(_lib.lib, ctypes.CDLL) and not isinstance(_lib.lib, ctypes.PyDLL)
    s = rebsim.Synth(duration=600.0)
    state = {"in_call": False, "ticks": 0}

    def work():
        n = len(s)
        sig, mark, spd = np.empty(n), np.empty(n), np.empty(n)
        state["in_call"] = True
        s._next(n, sig, mark, spd)
        state["in_call"] = False

    th = threading.Thread(target=work)
    th.start()
    while not state["in_call"] and th.is_alive():
        pass
    while state["in_call"]:
        state["ticks"] += 1
    th.join()
    assert s.position == len(s)
    assert state["ticks"] > 0  # with the GIL held through the call, this thread could not have run
