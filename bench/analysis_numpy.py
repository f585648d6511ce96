# SPDX-License-Identifier: GPL-3.0-or-later
"""The Sec. 3 chain of `rebsim analyze` written with numpy/scipy (Debian's python3-numpy,
python3-scipy, python3-h5py; run with /usr/bin/python3), the reference of bench_analyze.sh:
reads a `rebsim generate` folder (signal, marker, speed WAV files, impacts.csv) and a base pulse,
computes the spectrum, the mask of the pulse trimmed to the mean impact period, the envelope and
envelope spectrum (butter + filtfilt, hilbert, rfft), the three marker sets (pre-generated, shaft and
bearing-rate zero crossings of sin(2 pi order theta), linearly refined), their speed errors, and
per set the angle-domain signal (np.interp at equal angle steps between markers: linear, as the
brief for this comparison says; rebsim interpolates with a cubic spline) and its envelope order
spectrum with the sharpness of the fault order line; writes every array into results.h5.
Lengths as rebsim's: the record cut to its largest even 7-smooth length, each angle record to the
largest 7-smooth number of whole cycles, samples per cycle the smallest 7-smooth number >= the
longest cycle's samples.
usage: analysis_numpy.py GENERATE_DIR PULSE.wav OUT.h5 [ORDER]"""
import csv
import math
import sys

import h5py
import numpy as np
import warnings

import scipy.io.wavfile
import scipy.signal as sg

warnings.simplefilter("ignore", scipy.io.wavfile.WavFileWarning)  # libsndfile's PEAK chunk

DIR, PULSE, OUT = sys.argv[1:4]
ORDER = float(sys.argv[4]) if len(sys.argv) > 4 else 4.88


def smooth7(v):
    for p in (2, 3, 5, 7):
        while v % p == 0:
            v //= p
    return v == 1


def below7(v, even=False):
    while v > 1 and not (smooth7(v) and (not even or v % 2 == 0)):
        v -= 1
    return v


def amplitude(x):
    """One-sided amplitude spectrum, rebsim's scaling (DC and Nyquist not doubled)."""
    a = np.abs(np.fft.rfft(x)) * (2.0 / len(x))
    a[0] /= 2
    if len(x) % 2 == 0:
        a[-1] /= 2
    return a


def envelope(x, fs, hp, lp):
    y = sg.filtfilt(*sg.butter(4, hp, "highpass", fs=fs), x)
    e = np.abs(sg.hilbert(y))
    e = sg.filtfilt(*sg.butter(4, lp, "lowpass", fs=fs), e)
    return e - e.mean()


def sharpness(amp, df, center, half):
    k0, k1 = max(0, math.ceil((center - half) / df)), min(len(amp) - 1, math.floor((center + half) / df))
    band = amp[k0:k1 + 1] ** 2
    k = np.argmax(band)
    return (k0 + k) * df, band[max(0, k - 1):k + 2].sum() / band.sum()


fs, x = scipy.io.wavfile.read(DIR + "/signal.wav")
_, mk = scipy.io.wavfile.read(DIR + "/marker.wav")
_, speed = scipy.io.wavfile.read(DIR + "/speed.wav")
_, pulse = scipy.io.wavfile.read(PULSE)
x, mk, speed, pulse = (np.asarray(a, dtype=np.float64) for a in (x, mk, speed, pulse))
imp = np.array([float(r["t_s"]) for r in csv.DictReader(open(DIR + "/impacts.csv"))])
fs = float(fs)
n = len(x)
out = h5py.File(OUT, "w")

# Sec. 3.1: spectrum; 3.1.1: mask of the pulse trimmed to the mean impact period
n1 = below7(n, even=True)
amp = amplitude(x[:n1])
out["spectrum/amplitude"] = amp
period = (imp[-1] - imp[0]) / (len(imp) - 1)
nt = int(round(period * fs))
p = np.zeros(nt)
p[:min(nt, len(pulse))] = pulse[:nt]
mask = amplitude(p)
j = np.rint(np.arange(len(amp)) * (fs / n1) / (fs / nt)).astype(int)
ok = j < len(mask)
binned = np.sqrt(np.bincount(j[ok], weights=amp[ok] ** 2, minlength=len(mask)))
out["mask/mask"], out["mask/signal_binned"] = mask, binned

# Sec. 3.1.2: envelope and envelope spectrum
shaft = speed.mean()
env = envelope(x[:n1], fs, 2000.0, 500.0)
eamp = amplitude(env)
out["envelope/envelope"], out["envelope_spectrum/amplitude"] = env, eamp
print("envelope line sharpness %.4f" % sharpness(eamp, fs / n1, ORDER * shaft, 0.25 * shaft)[1])

# Sec. 3.2.1-3.2.3: markers
theta = np.concatenate(([0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) / fs)))
sets = {"pregenerated": (np.nonzero(mk >= 0.5)[0] / fs, ORDER)}
for name, order in (("shaft", 1.0), ("bearing", ORDER)):
    s = np.sin(2 * np.pi * order * theta)
    i = np.nonzero((s[:-1] < 0) & (s[1:] >= 0))[0] + 1
    sets[name] = ((i - 1 + s[i - 1] / (s[i - 1] - s[i])) / fs, order)
t_grid = np.arange(n) / fs
for name, (t, order) in sets.items():
    mid, hz = 0.5 * (t[1:] + t[:-1]), 1.0 / (order * np.diff(t))
    sel = (t_grid >= mid[0]) & (t_grid <= mid[-1])
    err = np.sqrt(np.mean((np.interp(t_grid[sel], mid, hz) - speed[sel]) ** 2))
    out["marker_sets/%s/markers/t_s" % name], out["marker_sets/%s/speed/shaft_hz" % name] = t, hz
    # Sec. 3.2.4-3.2.5: angular resampling (linear map, np.interp) and the envelope order spectrum
    cyc = below7(len(t) - 1)
    spc = int(math.ceil(np.max(np.diff(t[:cyc + 1])) * fs - 1e-9))
    while not smooth7(spc):
        spc += 1
    ta = np.interp(np.arange(cyc * spc) / spc, np.arange(cyc + 1), t[:cyc + 1])
    ang = np.interp(ta, t_grid, x)
    spr = spc * order
    oenv = envelope(ang, spr, 2000.0 / shaft, 500.0 / shaft)
    oamp = amplitude(oenv)
    out["marker_sets/%s/order_signal/value" % name], out["marker_sets/%s/order_spectrum/amplitude" % name] = ang, oamp
    pk, shp = sharpness(oamp, spr / len(ang), ORDER, 0.25)
    print("%-12s %5d markers, speed RMS error %.4f Hz, %d angle samples, peak order %.4f, sharpness %.4f"
          % (name, len(t), err, len(ang), pk, shp))
out.close()
