# SPDX-License-Identifier: GPL-3.0-or-later
"""rebsim.analyze: the library pipeline's report equal to `rebsim analyze` (summary.json as a dict,
every table of results.h5 bit for bit), the reference case's numbers, an independent scipy.signal
oracle on CWRU 130 (butter + filtfilt, hilbert: the envelope spectrum within 1e-6 of its peak),
float32 = float64, threads, the tables outliving the report, and the error paths."""
import gc
import json
import math

import numpy as np
import pytest

import rebsim

h5py = pytest.importorskip("h5py")


def tables_of_h5(path):
    """{'group/name': {column: array}} of a results.h5."""
    out = {}

    def walk(g, prefix):
        for k, v in g.items():
            if isinstance(v, h5py.Group):
                walk(v, prefix + k + "/")
        if "columns" in g.attrs:
            out[prefix.rstrip("/")] = {c: g[c][:] for c in g.attrs["columns"]}

    with h5py.File(path, "r") as f:
        walk(f, "")
    return out


def assert_equal_to_cli(a, out_dir, input_keys):
    cli = json.loads((out_dir / "summary.json").read_text())
    for k in input_keys:  # what each caller says about its inputs (the program: file names)
        cli.pop(k, None)
    mine = {k: v for k, v in a.summary.items() if k not in input_keys}
    assert mine == cli
    files = tables_of_h5(out_dir / "results.h5")
    assert set(files) == set(a.tables)
    for path, cols in files.items():
        for c, x in cols.items():
            assert np.array_equal(x, a.tables[path][c]), (path, c)


def test_generate_folder_equals_the_cli(run_cli, tmp):
    """A generate folder analysed by the program, and the same generated signal in memory."""
    run_cli("generate", "-o", tmp / "d", "--format", "csv", "--quiet")
    run_cli("analyze", tmp / "d", "--fs", 25000, "-o", tmp / "a", "--quiet")
    a = rebsim.analyze(rebsim.generate(format="csv"))
    assert a.summary["signal"] == "rebsim.generate()"
    assert_equal_to_cli(a, tmp / "a", ["signal"])


def test_speed_from_vibration_equals_the_cli(run_cli, tmp):
    """The tacholess source (issue 13): marker sets from the speed estimated from the signal itself,
    the folder's speed the truth only, as the program does it."""
    run_cli("generate", "-o", tmp / "d", "--format", "csv", "--duration", 2, "--quiet")
    run_cli("analyze", tmp / "d", "--fs", 25000, "--speed-from-vibration", "--rpm-range", "600,1500", "-o",
            tmp / "a", "--quiet")
    a = rebsim.analyze(rebsim.generate(duration=2, format="csv"), speed_from_vibration=True, rpm_range=(600, 1500))
    assert a.sets == ["vibration_shaft", "vibration_bearing"] and a.summary["speed_from_vibration"] is True
    assert_equal_to_cli(a, tmp / "a", ["signal"])
    err = a.report["tacholess"]["error"]
    assert err["rms_pct"] < 1.0  # within 1 % RMS of the true speed (docs/runup.md)
    with pytest.raises(rebsim.InvalidParameterError, match="rpm_range=\\(LO, HI\\) is needed"):
        rebsim.analyze(rebsim.generate(duration=1), speed_from_vibration=True)


def test_options_equal_the_cli(run_cli, tmp, data_dir):
    rec = data_dir / "cwru" / "130.mat"
    args = ["--fs", 12000, "--variable", "X130_DE_time", "--rpm", 1796, "--bearing", "6205", "--fault", "outer",
            "--hp", 1500, "--lp", 800, "--harmonics", 5, "--window", "hann", "--welch", 4096, "--squared",
            "--tol", 0.02, "--spc", 128, "--interp", "steffen"]
    run_cli("analyze", rec, *args, "-o", tmp / "a", "--quiet")
    a = rebsim.analyze(rec, fs=12000, variable="X130_DE_time", rpm=1796, bearing="6205", fault="outer", hp=1500,
                       lp=800, harmonics=5, window="hann", welch=4096, squared=True, tol=0.02, spc=128,
                       interp="steffen")
    assert_equal_to_cli(a, tmp / "a", ["signal", "rpm_source"])
    assert "spectrum_welch" in a.tables and len(a.report["envelope"]["lines"]) == 5


def test_reference_case_numbers():
    g = rebsim.generate()
    a = rebsim.analyze(g)
    r = a.report
    assert r["fault_order"] == 4.88 and r["mask_period_s"] == pytest.approx(0.0123, abs=1e-4)
    assert r["mask_resolution_hz"] == pytest.approx(81.4, abs=1)  # the paper's 82 Hz
    sets = {s["label"]: s for s in r["sets"]}
    assert sets["pregenerated"]["markers"] == 82 and sets["shaft"]["markers"] == 16
    assert 79 <= sets["bearing"]["markers"] <= 82
    pre = sets["pregenerated"]["fault_orders"][0]
    # the envelope order spectrum is sharp at BPFO 4.88 with the pre-generated markers: the line
    # on its bin (the bin is 1 / revolutions)
    assert abs(pre["sharpness_peak"] - 4.88) <= sets["pregenerated"]["order_bin"]
    t = a.order_spectrum("pregenerated")
    above = t.axis > 1  # the highest line above the low-order skirt
    assert abs(t.axis[above][np.argmax(t["amplitude"][above])] - 4.88) <= sets["pregenerated"]["order_bin"]
    # sharp only with the pre-generated markers: smeared with the reconstructed ones (3rd harmonic)
    s3 = {k: s["fault_orders"][2]["sharpness"] for k, s in sets.items()}
    assert s3["pregenerated"] > s3["bearing"] > s3["shaft"]
    # the summary's numbers are the report's at 12 significant digits
    assert float(f"{r['fault_hz']:.12g}") == a.summary["fault_hz"]


def test_scipy_oracle_cwru_130(data_dir):
    """An independent implementation of Sec. 3.1.2 with scipy.signal: Butterworth order 4 by
    second-order sections, forward-backward (sosfiltfilt) with the library's documented end
    extension (odd for the band, even for the envelope low-pass, pad = max(3 (order + 1),
    ceil(4 fs / fc)) samples), the analytic signal by scipy.signal.hilbert, its magnitude,
    the mean removed, the one-sided amplitude spectrum. Equal within 1e-6 of the peak."""
    sig = pytest.importorskip("scipy.signal")
    x, fs = rebsim.read(data_dir / "cwru" / "130.mat", variable="X130_DE_time", fs=12000)
    a = rebsim.analyze(x, fs, rpm=1796, bearing="6205", fault="outer")
    n = a.report["samples_used"]  # the record cut to an FFT-friendly length (documented)
    assert n <= len(x) and len(x) - n < 0.01 * len(x)
    y = x[:n]
    pad = lambda fc: max(3 * (4 + 1), math.ceil(4 * fs / fc))  # noqa: E731
    hp = sig.sosfiltfilt(sig.butter(4, 2000, "highpass", fs=fs, output="sos"), y, padtype="odd", padlen=pad(2000))
    env = np.abs(sig.hilbert(hp))
    env = sig.sosfiltfilt(sig.butter(4, 500, "lowpass", fs=fs, output="sos"), env, padtype="even", padlen=pad(500))
    env -= env.mean()
    spec = np.abs(np.fft.rfft(env)) / n
    spec[1:(n + 1) // 2] *= 2  # one-sided: every bin but DC (and Nyquist for even n) doubled
    mine = a.envelope_spectrum["amplitude"]
    assert len(mine) == len(spec)
    peak = spec.max()
    assert np.max(np.abs(mine - spec)) <= 1e-6 * peak
    # the peak is the outer-race line: BPFO 3.5848 x 1796 rpm / 60 = 107.3 Hz (CWRU slip: 107.7)
    f_peak = np.argmax(spec) * fs / n
    assert abs(f_peak - 3.5848 * 1796 / 60) < 1.0
    assert np.argmax(mine) == np.argmax(spec)
    assert np.max(np.abs(a.tables["envelope"]["envelope"] - env)) <= 1e-6 * np.abs(env).max()


def test_float32_threads_and_lifetime():
    g = rebsim.generate(duration=2.0, snr=5)
    x32 = g.signal.astype(np.float32)
    a = rebsim.analyze(x32, g.fs, speed=g.speed, order=4.88, threads=1)
    b = rebsim.analyze(x32.astype(np.float64), g.fs, speed=g.speed, order=4.88, threads=2)
    assert a.summary == b.summary
    for p in a.tables:
        for c in a.tables[p].columns:
            assert np.array_equal(a.tables[p][c], b.tables[p][c]), (p, c)
    col = a.envelope_spectrum["amplitude"]
    copy = col.copy()
    assert not col.flags.owndata  # the library's memory, no copy
    del a
    gc.collect()
    assert np.array_equal(col, copy)  # the pipeline lives as long as an array of it


def test_sources_rpm_tacho_markers():
    g = rebsim.generate(duration=2.0, speed="constant", rpm=1200)
    a = rebsim.analyze(g.signal, g.fs, rpm=1200, order=4.88)
    assert a.sets == ["shaft", "bearing"] and a.report["mean_shaft_source"] == "rpm"
    # a tacho: one pulse per revolution of the shaft angle
    t = np.arange(len(g)) / g.fs
    tacho = (np.mod(t * 20.0, 1.0) < 0.1).astype(float) * 5.0
    a = rebsim.analyze(g.signal, g.fs, tacho=tacho, order=4.88)
    assert a.sets == ["tacho"] and 39 <= a.report["sets"][0]["markers"] <= 41
    a = rebsim.analyze(g.signal, g.fs, markers=g.marker_times, marker_order=4.88, order=4.88)
    assert a.sets == ["pregenerated"] and a.report["sets"][0]["markers"] == len(g.impacts)
    a = rebsim.analyze(g.signal, g.fs)  # no speed information: what is skipped is said
    assert a.sets == [] and any("no speed information" in n for n in a.notes)


ERRORS = [
    (dict(hp=12500), "envelope.hp_hz: 12500 Hz is at or above the Nyquist frequency 12500 Hz \\(keyword hp\\)"),
    (dict(lp=-1), "envelope.lp_hz"),
    (dict(filter_order=20), "outside 1..16"),
    (dict(harmonics=0), "fault.harmonics"),
    (dict(order=4.88), "fault.order: a fault order needs speed information"),
    (dict(window="blackman"), "window: unknown value 'blackman'"),
    (dict(interp="nearest"), "interp: unknown value"),
    (dict(bands=[(3000, 2000)]), "mask.bands"),
    (dict(welch=4099), "prime factor above 7"),
    (dict(speed=np.ones(10)), "speed: 10 samples, the signal has 25000"),
    (dict(rpm=-5), "input.rpm"),
    (dict(order=4.88, bearing="6205", fault="outer"), "either order or bearing"),
    (dict(bearing="6205"), "bearing and fault go together"),
    (dict(arrays=("everything",)), "arrays: unknown series"),
]


@pytest.mark.parametrize("kw,msg", ERRORS)
def test_errors(kw, msg):
    x = rebsim.generate().signal
    with pytest.raises(rebsim.InvalidParameterError, match=msg):
        rebsim.analyze(x, 25000.0, **kw)


def test_signal_errors():
    x = rebsim.generate().signal.copy()
    x[100] = np.nan
    with pytest.raises(rebsim.InvalidParameterError, match="signal sample 100 is NaN"):
        rebsim.analyze(x, 25000.0)
    with pytest.raises(rebsim.InvalidParameterError, match="fs"):
        rebsim.analyze(x)
    with pytest.raises(rebsim.InvalidParameterError, match="need >= 4"):
        rebsim.analyze(np.zeros(3), 25000.0)
    with pytest.raises(rebsim.NoDataError, match="'nosuch' is not in the catalogue"):
        rebsim.analyze(np.zeros(1000), 1000.0, rpm=600, bearing="nosuch", fault="outer")
