# SPDX-License-Identifier: GPL-3.0-or-later
"""The reference case of Jablonski 2022 end to end from Python, with matplotlib figures.

Generation (Sec. 2): 25 kHz, 1 s, 1000 rpm +/- 5.5 Hz at 1 Hz, BPFO 4.88, 2 % jitter, the built-in
SYNTHETIC base pulse (a stand-in, not a measurement). Analysis (Sec. 3): spectrum and the mask of
one pulse of average length, envelope spectrum (HP 2000 Hz, envelope, LP 500 Hz), phase markers
pre-generated and reconstructed (shaft rate, bearing rate), angular resampling, envelope order
spectra. Prints the paper's numbers and writes the figures as PNG into the output folder.

Run from the project folder after `make build`: python3 examples/python/paper_case.py [OUT]
(default out/python_paper). The package is taken from this tree's python/ folder; when the python3
found first lacks numpy (pyenv, conda), the script runs itself again with Debian's /usr/bin/python3.
"""
import os
import sys

TREE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "python")
if os.path.isdir(os.path.join(TREE, "rebsim")):
    sys.path.insert(0, TREE)
try:
    import numpy  # noqa: F401
except ImportError:
    debian = "/usr/bin/python3"
    if os.path.exists(debian) and os.path.realpath(sys.executable) != os.path.realpath(debian):
        os.execv(debian, [debian, *sys.argv])
    raise

import matplotlib
matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import rebsim  # noqa: E402

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join("out", "python_paper")
os.makedirs(out, exist_ok=True)
SYN = "built-in SYNTHETIC pulse (not a measurement)"

# ---- Sec. 2.2: the base pulse, full length and trimmed (Figs. 5-6)
pulse = rebsim.pulse.builtin()
trims = rebsim.pulse.inspect(pulse)
fig, axes = plt.subplots(len(trims) + 1, 1, figsize=(10, 2.2 * (len(trims) + 1)), constrained_layout=True)
axes[0].plot(pulse.t, pulse.x, lw=0.6)
axes[0].set(title=f"Base pulse: {SYN}", xlabel="Time [s]", ylabel="Acceleration [g]")
for ax, t in zip(axes[1:], trims):
    f = np.fft.rfftfreq(t.samples, 1 / pulse.fs)
    amp = np.abs(np.fft.rfft(t.x)) * 2 / t.samples
    ax.semilogy(f, amp, lw=0.6)
    ax.set_ylim(amp.max() * 1e-5, amp.max() * 3)  # the DC bin is ~0: its own DC was removed
    ax.plot(t.resonances["freq_hz"], t.resonances["amplitude"], "rv", ms=4, label="resonances")
    ax.set(title=f"trimmed to {t.length_s:g} s: {t.resolution_hz:g} Hz bins, {t.n_agree} of "
                 f"{len(t.resonances)} resonances agree with 0.5 s", ylabel="Amplitude [g]")
    ax.legend(loc="upper right")
axes[-1].set_xlabel("Frequency [Hz]")
fig.savefig(os.path.join(out, "fig06_trimmed_pulses.png"), dpi=110)

# ---- Sec. 2.3-2.4: the hybrid signal (Figs. 9, 10, 13)
g = rebsim.generate()
per = g.impacts["period_s"][np.isfinite(g.impacts["period_s"])]
print(f"generated: {len(g)} samples at {g.fs:g} Hz, {len(g.impacts)} impacts, mean period {per.mean():.4f} s "
      f"({'SYNTHETIC' if g.meta['pulse']['synthetic'] else 'measured'} pulse)")
fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True, constrained_layout=True)
a1.plot(g.t, g.signal, lw=0.4)
a1.vlines(g.marker_times, g.signal.min(), g.signal.max(), colors="r", lw=0.3, label="phase marker")
a1.set(title=f"Hybrid signal ({SYN})", ylabel="Acceleration [g]")
a1.legend(loc="upper right")
a2.plot(g.t, g.speed * 60, lw=0.8)
a2.set(title="Shaft speed", xlabel="Time [s]", ylabel="Speed [rpm]")
fig.savefig(os.path.join(out, "fig13_signal_speed.png"), dpi=110)

# ---- Sec. 3: the analysis, as `rebsim analyze` does it on a generate folder
a = rebsim.analyze(g)
r = a.report
print(f"mask: period {r['mask_period_s']:.4f} s, resolution {r['mask_resolution_hz']:.1f} Hz")
sets = {s["label"]: s for s in r["sets"]}
print("markers: " + ", ".join(f"{k} {s['markers']}" for k, s in sets.items()))
for k, s in sets.items():
    h1 = s["fault_orders"][0]
    print(f"envelope order spectrum, {k} markers: peak at order {h1['sharpness_peak']:.2f}, "
          f"sharpness {h1['sharpness']:.3f}")

sp, mk = a.spectrum, a.table("mask")
fig, ax = plt.subplots(figsize=(10, 4), constrained_layout=True)
ax.plot(sp.axis, 20 * np.log10(sp["amplitude"] + 1e-12), lw=0.4, label=f"signal ({sp.axis_step:g} Hz bins)")
if mk is not None:
    ax.plot(mk.axis, 20 * np.log10(mk["mask"] + 1e-12), "r.-", ms=3,
            label=f"mask: one pulse of the mean period ({mk.axis_step:.0f} Hz bins)")
    ax.plot(mk.axis, 20 * np.log10(mk["signal_binned"] + 1e-12), "k--", lw=0.8,
            label="signal summed into the mask's bins")
ax.set(title="Spectrum and the single-pulse mask (Fig. 14)", xlabel="Frequency [Hz]", ylabel="Amplitude [dB re 1 g]")
ax.legend()
fig.savefig(os.path.join(out, "fig14_spectrum_mask.png"), dpi=110)

es = a.envelope_spectrum
fig, ax = plt.subplots(figsize=(10, 4), constrained_layout=True)
ax.plot(es.axis, es["amplitude"], lw=0.7)
for h in range(1, 4):
    ax.axvline(h * r["fault_hz"], color="r", ls="--", lw=0.7)
ax.set(xlim=(0, 4 * r["fault_hz"]), title="Envelope spectrum (HP 2000 Hz, LP 500 Hz): smeared by the speed "
       "fluctuation (Fig. 15)", xlabel="Frequency [Hz]", ylabel="Amplitude [g]")
fig.savefig(os.path.join(out, "fig15_envelope_spectrum.png"), dpi=110)

fig, ax = plt.subplots(figsize=(10, 4), constrained_layout=True)
ax.plot(g.t, g.speed, "k", lw=1.2, label="true speed")
for k in a.sets:
    t = a.table("speed", k)
    ax.plot(t.axis, t["shaft_hz"], ".-", ms=3, lw=0.7, label=f"from {k} markers ({sets[k]['markers']})")
ax.set(title="Shaft speed from the marker sets (Fig. 19)", xlabel="Time [s]", ylabel="Speed [Hz]")
ax.legend()
fig.savefig(os.path.join(out, "fig19_marker_speed.png"), dpi=110)

fig, axes = plt.subplots(len(a.sets), 1, figsize=(10, 2.6 * len(a.sets)), sharex=True, constrained_layout=True)
for ax, k in zip(np.atleast_1d(axes), a.sets):
    t = a.order_spectrum(k)
    ax.plot(t.axis, t["amplitude"], lw=0.7)
    for h in range(1, 4):
        ax.axvline(h * r["fault_order"], color="r", ls="--", lw=0.6)
    ax.set(xlim=(0, 16), title=f"envelope order spectrum, {k} markers ({sets[k]['markers']})", ylabel="Amplitude [g]")
ax.set_xlabel("Order [events per revolution]")
fig.savefig(os.path.join(out, "fig21_order_spectra.png"), dpi=110)
print(f"figures in {out}/: " + ", ".join(sorted(f for f in os.listdir(out) if f.endswith(".png"))))
