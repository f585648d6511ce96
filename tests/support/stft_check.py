# SPDX-License-Identifier: GPL-3.0-or-later
"""Oracle of test_stft and test_maps: scipy.signal.stft / spectrogram on the record the C test
wrote, compared with rebsim's STFT. argv: DIR (x.f64, out.f64, params.json; its "tol" is the relative
difference allowed, default 1e-12). Exit 0 passed,
1 failed, 77 skipped (no numpy/scipy)."""
import json
import os
import sys

try:
    import numpy as np
    import scipy.signal as ss
except ImportError as e:  # pragma: no cover
    from oracle_skip import missing

    missing("%s (Debian python3-numpy, python3-scipy)" % e)

d = sys.argv[1]
p = json.load(open(os.path.join(d, "params.json")))
x = np.fromfile(os.path.join(d, "x.f64"), dtype="<f8")
got = np.fromfile(os.path.join(d, "out.f64"), dtype="<f8")
fs, nw, hop, nfft = p["fs_hz"], p["window_len"], p["hop"], p["nfft"]
win = {"hann": "hann", "none": "boxcar", "flattop": "flattop"}[p["window"]]
if win == "flattop":
    # rebsim's flat-top coefficients (spectrum.h), DFT-even like scipy's periodic windows
    a = [0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368]
    ph = 2 * np.pi * np.arange(nw) / nw
    win = a[0] - a[1] * np.cos(ph) + a[2] * np.cos(2 * ph) - a[3] * np.cos(3 * ph) + a[4] * np.cos(4 * ph)
k0, nb = p["first_bin"], p["bins"]
if p["scale"] == "amplitude":
    f, t, Z = ss.stft(x, fs, window=win, nperseg=nw, noverlap=nw - hop, nfft=nfft, boundary=None,
                      padded=False, detrend=False, return_onesided=True)
    want = np.abs(Z)
    c = np.full(want.shape[0], 2.0)
    c[0] = 1.0
    if nfft % 2 == 0:
        c[-1] = 1.0
    want = want * c[:, None]
else:
    f, t, want = ss.spectrogram(x, fs, window=win, nperseg=nw, noverlap=nw - hop, nfft=nfft,
                                detrend=False, scaling="density", mode="psd")
want = want[k0:k0 + nb, :].T  # frames x bins, as rebsim
if want.shape[0] != p["frames"]:
    print("frames: scipy %d, rebsim %d" % (want.shape[0], p["frames"]))
    sys.exit(1)
got = got.reshape(want.shape)
err = np.max(np.abs(got - want)) / np.max(np.abs(want))
terr = np.max(np.abs(t - (np.arange(len(t)) * hop + nw / 2) / fs))
print("scipy %s: %d frames x %d bins, max relative difference %.3g, frame times %.3g s" %
      (p["scale"], want.shape[0], want.shape[1], err, terr))
sys.exit(0 if err < p.get("tol", 1e-12) and terr < 1e-12 else 1)
