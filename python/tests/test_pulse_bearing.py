# SPDX-License-Identifier: GPL-3.0-or-later
"""rebsim.pulse (builtin, select, inspect, decay_time) and rebsim.bearing against the program's
output, their defaults from the library, and their error paths."""
import json

import numpy as np
import pytest

import rebsim
from rebsim import _lib


def test_builtin_equals_the_program(run_cli, tmp):
    run_cli("pulse", "builtin", "-o", tmp / "b.csv")
    p = rebsim.pulse.builtin()
    assert p.synthetic and p.label == rebsim.pulse.builtin_label() and "not a measurement" in p.label
    assert p.fs == 25000.0 and len(p) == 12500 and p.meta["synthetic"] is True
    assert np.array_equal(np.loadtxt(tmp / "b.csv", skiprows=1), p.x)
    assert np.asarray(p) is p.x
    assert "SYNTHETIC" in repr(p)
    assert len(rebsim.pulse.builtin(48000)) == 24000
    with pytest.raises(rebsim.InvalidParameterError, match="fs: .*outside 1600"):
        rebsim.pulse.builtin(100)


def test_decay_time():
    d, ok = rebsim.pulse.decay_time(rebsim.pulse.builtin())
    assert ok and abs(d - 0.451) < 0.002  # `rebsim pulse builtin` prints decay time 0.4510 s
    with pytest.raises(rebsim.InvalidParameterError):
        rebsim.pulse.decay_time(np.ones(5), fs=1000)  # shorter than one 10 ms window
    with pytest.raises(rebsim.NoDataError, match="all zero"):
        rebsim.pulse.decay_time(np.zeros(1000), fs=1000)


def test_select_equals_the_program(run_cli, tmp, data_dir):
    rec = data_dir / "impact-pyfrf" / "impact1_resp.f32"
    force = data_dir / "impact-pyfrf" / "impact1_force.f32"
    for extra, kw in (([], {}), (["--length", 0.2, "--exp-window", 0.1, "--keep-dc"],
                                 {"length_s": 0.2, "exp_end": 0.1, "keep_dc": True}),
                      (["--force", force, "--length", 0.3], {"force": force, "length_s": 0.3})):
        r = run_cli("pulse", "select", rec, "--fs", 25600, "--json", "-o", tmp / "p.csv", *extra)
        js = json.loads(r.stdout)
        s = rebsim.pulse.select(rec, fs=25600, **kw)
        assert np.array_equal(np.loadtxt(tmp / "p.csv", skiprows=1), s.pulse.x)
        assert len(s.hits) == len(js["hits"]) and s.chosen + 1 == js["chosen"]
        assert s.h1_hits == js["h1_hits"] and round(s.start_s, 6) == js["pulse_start_s"]
        for h, j in zip(s.hits, js["hits"]):
            assert round(h["onset_s"], 6) == j["onset_s"] and float(f"{h['peak']:.9g}") == j["peak"]
            assert bool(h["saturated"]) == j["saturated"] and int(h["distinct"]) == j["distinct"]
        assert float(f"{s.stats['noise_rms']:.9g}") == js["noise_rms"]
        assert s.pulse.source == "selected" and not s.pulse.synthetic
    # an array with its rate gives the same selection as the file
    x, fs = rebsim.read(rec, fs=25600)
    assert np.array_equal(rebsim.pulse.select(x, fs=fs).pulse.x, rebsim.pulse.select(rec, fs=25600).pulse.x)


def test_select_defaults_are_the_library_s():
    c = _lib.reb_pulse_select_config_default(1.0)
    assert f"[{c.pre_trigger_s}]" in rebsim.pulse.select.__doc__
    assert f"[{c.hits.threshold_db}]" in rebsim.pulse.select.__doc__


def test_select_errors(tmp):
    quiet = 1e-3 * np.sin(np.arange(20000) * 0.01)
    with pytest.raises(rebsim.NoDataError, match="no hit found"):
        rebsim.pulse.select(quiet, fs=25600)
    with pytest.raises(rebsim.InvalidParameterError, match="give fs"):
        rebsim.pulse.select(quiet)
    rec = np.zeros(51200)
    rec[5000:5000 + 12500] += rebsim.pulse.builtin(25600).x[:12500]
    with pytest.raises(rebsim.RangeError):
        rebsim.pulse.select(rec, fs=25600, length_s=1.9)
    with pytest.raises(rebsim.InvalidParameterError, match="exp_end"):
        rebsim.pulse.select(rec, fs=25600, exp_end=0)
    with pytest.raises(rebsim.InvalidParameterError, match="adc_bits 40"):
        rebsim.pulse.select(rec, fs=25600, adc_bits=40)
    with pytest.raises(rebsim.InvalidParameterError, match="either full_scale or adc_bits"):
        rebsim.pulse.select(rec, fs=25600, adc_bits=16, full_scale=55)
    with pytest.raises(rebsim.NoDataError, match="every hit saturated|saturated"):
        rebsim.pulse.select(rec, fs=25600, full_scale=1.0)
    with pytest.raises(rebsim.InvalidParameterError, match="force: 10 samples"):
        rebsim.pulse.select(rec, fs=25600, force=np.zeros(10))


def test_inspect_equals_the_program(run_cli, tmp):
    run_cli("pulse", "builtin", "-o", tmp / "b.wav")
    for extra, kw in (([], {}), (["--lengths", "0.3,0.1", "--exp-window", 0.5, "--peaks", 3],
                                 {"lengths": [0.3, 0.1], "exp_end": 0.5, "max_peaks": 3})):
        js = json.loads(run_cli("pulse", "inspect", tmp / "b.wav", "--json", *extra).stdout)
        r = rebsim.pulse.inspect(tmp / "b.wav", **kw)
        assert len(r) == len(js["lengths"]) and r.trims[r.reference].length_s == js["reference_length_s"]
        for t, j in zip(r, js["lengths"]):
            assert t.samples == j["samples"] and t.n_agree == j["agree"]
            assert [float(f"{f:.6g}") for f in t.resonances["freq_hz"]] == [q["freq_hz"] for q in j["resonances"]]
            assert list(t.resonances["agrees"]) == [q["agrees"] for q in j["resonances"]]
    r = rebsim.pulse.inspect(rebsim.pulse.builtin())
    assert [t.length_s for t in r] == [0.5, 0.2, 0.05, 0.01]  # the library's default lengths
    assert abs(r[0].resonances["freq_hz"][0] - 1850) <= 2  # the dominant mode of the built-in pulse


def test_inspect_errors():
    p = rebsim.pulse.builtin()
    with pytest.raises(rebsim.RangeError, match="shorter than the requested length 0.7 s"):
        rebsim.pulse.inspect(p, lengths=[0.7])
    with pytest.raises(rebsim.InvalidParameterError, match="max_peaks 0"):
        rebsim.pulse.inspect(p, max_peaks=0)
    with pytest.raises(rebsim.InvalidParameterError, match="not a positive length"):
        rebsim.pulse.inspect(p, lengths=[-1])


def test_bearing_orders_equal_the_program(run_cli):
    for name in ("6205", "6203", "ZA-2115", "NICE"):
        js = json.loads(run_cli("bearing", name, "--json").stdout)
        o = rebsim.bearing.orders(name)
        assert o["name"] == js["name"]
        for k, K in (("ftf", "FTF"), ("bpfo", "BPFO"), ("bpfi", "BPFI"), ("bsf", "BSF"), ("bsf2", "2xBSF")):
            assert round(o[k], 6) == js["orders"][K]
    o = rebsim.bearing.orders("6205")
    assert abs(o["bpfo"] - 3.5848) < 1e-4 and abs(o["bpfi"] - 5.4152) < 1e-4
    assert abs(o["ftf"] - 0.3983) < 1e-4 and abs(o["bsf"] - 2.3567) < 1e-4
    # a geometry gives the same orders as its catalogue entry; the formulas of bearing.h
    g = rebsim.bearing.geometry("SKF 6205-2RS")
    assert rebsim.bearing.orders(g)["bpfo"] == o["bpfo"]
    n, d, D = 9, 0.3126, 1.537
    assert rebsim.bearing.orders(elements=n, element_diameter=d, pitch_diameter=D)["bpfo"] == \
        pytest.approx(n / 2 * (1 - d / D), rel=1e-15)
    assert rebsim.bearing.order("6205", "inner") == o["bpfi"]
    assert rebsim.bearing.order("6205", "2xbsf") == o["bsf2"]
    names = [e["name"] for e in rebsim.bearing.catalogue()]
    assert "SKF 6205-2RS" in names and len(names) == 4


def test_bearing_errors():
    with pytest.raises(rebsim.NoDataError, match="'nosuch' is not in the catalogue"):
        rebsim.bearing.orders("nosuch")
    with pytest.raises(rebsim.InvalidParameterError, match="must be smaller than pitch diameter"):
        rebsim.bearing.orders(elements=9, element_diameter=2, pitch_diameter=1)
    with pytest.raises(rebsim.InvalidParameterError, match="whole number"):
        rebsim.bearing.orders(elements=9.5, element_diameter=0.3, pitch_diameter=1.5)
    with pytest.raises(rebsim.InvalidParameterError, match="pitch_diameter missing"):
        rebsim.bearing.orders(elements=9, element_diameter=0.3)
    with pytest.raises(rebsim.InvalidParameterError, match="unknown fault kind 'hub'"):
        rebsim.bearing.order("6205", "hub")
