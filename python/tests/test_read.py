# SPDX-License-Identifier: GPL-3.0-or-later
"""rebsim.read: round trips through every format (files written by numpy, the standard library's
wave module and scipy.io - independent writers), the CWRU record against scipy.io.loadmat, cuts,
resampling, the library's buffer freed with the array, and every error path."""
import os
import resource
import wave

import numpy as np
import pytest

import rebsim

RNG = np.random.default_rng(2385)


def test_npy_raw_text_round_trips(tmp):
    x = RNG.standard_normal(5000)
    np.save(tmp / "x.npy", x)
    s = rebsim.read(tmp / "x.npy", fs=12000)
    assert s.fs == 12000 and np.array_equal(s.x, x)
    x.astype("<f8").tofile(tmp / "x.f64")
    assert np.array_equal(rebsim.read(tmp / "x.f64", fs=1000).x, x)
    x.astype("<f4").tofile(tmp / "x.f32")
    assert np.array_equal(rebsim.read(tmp / "x.f32", fs=1000).x, x.astype(np.float32).astype(np.float64))
    # text with a time column: the rate from the times; values exact (repr = shortest round trip)
    t = np.arange(400) / 8000
    (tmp / "x.csv").write_text("t,acc\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(t, x[:400])))
    s = rebsim.read(tmp / "x.csv")
    assert s.fs == pytest.approx(8000, rel=1e-9) and np.array_equal(s.x, x[:400])
    # 2-D npy: a channel by index
    y = RNG.standard_normal((3, 1000))
    np.save(tmp / "y.npy", y)
    assert np.array_equal(rebsim.read(tmp / "y.npy", channel=2, fs=100).x, y[2])
    x_, fs_ = rebsim.read(tmp / "x.npy", fs=12000)  # unpacks as (x, fs)
    assert fs_ == 12000 and len(x_) == 5000


def test_wav_pcm_and_channels(tmp):
    """Integer PCM is normalised to [-1, 1): code / 32768; several channels need a choice."""
    codes = np.array([[0, 32767], [-32768, 1], [12345, -2]], dtype="<i2")
    with wave.open(str(tmp / "st.wav"), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(8000)
        w.writeframes(codes.tobytes())
    with pytest.raises(rebsim.InvalidParameterError, match="st.wav has 2 channels: choose one"):
        rebsim.read(tmp / "st.wav")
    s = rebsim.read(tmp / "st.wav", channel=1)
    assert s.fs == 8000 and np.array_equal(s.x, codes[:, 1] / 32768.0)
    with pytest.raises(rebsim.RangeError, match="channel 2 requested but the file has 2 channels"):
        rebsim.read(tmp / "st.wav", channel=2)


def test_mat_variables(tmp):
    sio = pytest.importorskip("scipy.io")
    a, b = RNG.standard_normal(300), RNG.standard_normal(200)
    sio.savemat(tmp / "m.mat", {"acc": a.reshape(-1, 1), "vel": b, "fs": 5000.0})
    s = rebsim.read(tmp / "m.mat", variable="acc")
    assert s.fs == 5000 and np.array_equal(s.x, a)
    assert np.array_equal(rebsim.read(tmp / "m.mat", variable="vel").x, b)
    with pytest.raises(rebsim.InvalidParameterError, match="acc, vel"):
        rebsim.read(tmp / "m.mat")  # two candidates: ambiguous
    with pytest.raises(rebsim.NoDataError, match="nosuch"):
        rebsim.read(tmp / "m.mat", variable="nosuch")


def test_cwru_record_equals_scipy(data_dir):
    sio = pytest.importorskip("scipy.io")
    path = data_dir / "cwru" / "130.mat"
    s = rebsim.read(path, variable="X130_DE_time", fs=12000)
    ref = sio.loadmat(path)["X130_DE_time"].ravel()
    assert s.fs == 12000 and np.array_equal(s.x, ref)


def test_cut_dc_resample(tmp):
    x = RNG.standard_normal(10000) + 3.0
    np.save(tmp / "x.npy", x)
    s = rebsim.read(tmp / "x.npy", fs=1000, start_s=2.0, length_s=3.0)
    assert np.array_equal(s.x, x[2000:5000])
    d = rebsim.read(tmp / "x.npy", fs=1000, start_s=2.0, length_s=3.0, remove_dc=True)
    assert abs(d.x.mean()) < 1e-12 and np.allclose(d.x, x[2000:5000] - x[2000:5000].mean(), atol=1e-12)
    r = rebsim.read(tmp / "x.npy", fs=1000, resample_to=500)
    assert r.fs == 500 and len(r.x) == 5000


def test_buffer_freed_with_the_array(tmp):
    """x is the library's buffer (no copy), freed when the array goes: 300 reads of 8 MB hold no
    more than a few of them."""
    np.zeros(1_000_000).tofile(tmp / "big.f64")
    s = rebsim.read(tmp / "big.f64", fs=1.0)
    assert not s.x.flags.owndata
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for _ in range(300):
        x = rebsim.read(tmp / "big.f64", fs=1.0).x
        assert x[12345] == 0.0
        del x
    grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) * 1024
    limit = 200e6 + (300e6 if os.environ.get("REB_SANITIZE") else 0)  # ASan's quarantine: up to 256 MB
    assert grown < limit, f"{grown / 1e6:.0f} MB kept by 300 reads of 8 MB"
    view = rebsim.read(tmp / "big.f64", fs=1.0).x[10:20]  # a view keeps the buffer alive
    assert np.all(view == 0.0)


def test_read_errors(tmp):
    with pytest.raises(rebsim.FileError, match="cannot open '.*nosuch.wav'") as e:
        rebsim.read(tmp / "nosuch.wav")
    assert isinstance(e.value, OSError) and e.value.code == -3 and e.value.code_name == "EIO"
    (tmp / "t.f32").write_bytes(b"\0" * 7)
    with pytest.raises(rebsim.FormatError, match="truncated"):
        rebsim.read(tmp / "t.f32", fs=100)
    np.save(tmp / "nan.npy", np.array([0.0, 1.0, 2.0, np.nan]))
    with pytest.raises(rebsim.FormatError, match="sample 3 is NaN"):
        rebsim.read(tmp / "nan.npy", fs=100)
    with pytest.raises(rebsim.InvalidParameterError, match="give it with fs="):
        rebsim.read(tmp / "nan.npy")
    (tmp / "e.csv").write_text("# nothing\n")
    with pytest.raises(rebsim.NoDataError):
        rebsim.read(tmp / "e.csv", fs=100)
    with pytest.raises(rebsim.InvalidParameterError, match="unknown input file kind 'ogg'"):
        rebsim.read(tmp / "nan.npy", kind="ogg")
    with pytest.raises(rebsim.FileError, match="it is a folder"):
        rebsim.read(tmp)
    np.save(tmp / "x.npy", np.zeros(100))
    with pytest.raises(rebsim.RangeError, match="after the end of the data"):
        rebsim.read(tmp / "x.npy", fs=100, start_s=5)
