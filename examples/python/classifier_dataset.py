# SPDX-License-Identifier: GPL-3.0-or-later
"""A labelled dataset for a fault classifier in 20 lines: 3 fault classes of SKF 6205 (outer race,
inner race, rolling element) at random speeds and noise levels, envelope-order features, a
nearest-centroid classifier and its accuracy on held-out examples. Built-in SYNTHETIC pulse.
Run: PYTHONPATH=python /usr/bin/python3 examples/python/classifier_dataset.py"""
import numpy as np
import rebsim
from scipy.signal import hilbert

rng = np.random.default_rng(2385)
orders = rebsim.bearing.orders("6205")
X, y = [], []
for label, fault in enumerate(("outer", "inner", "ball")):
    for k in range(40):
        rpm = rng.uniform(800, 1800)
        g = rebsim.generate(duration=1.0, speed="constant", rpm=rpm, bearing="6205", fault=fault,
                            snr=rng.uniform(-5, 10), seed=k, noise_seed=k, load_zone_depth=0.5 * (fault == "inner"))
        env = np.abs(hilbert(g.signal - g.signal.mean()))
        spec, f = np.abs(np.fft.rfft(env - env.mean())), np.fft.rfftfreq(len(env), 1 / g.fs) / (rpm / 60)  # orders
        X.append([spec[np.abs(f - h * orders[o]).argmin()] for o in ("bpfo", "bpfi", "bsf2") for h in (1, 2)])
        y.append(label)
X, y = np.log(np.array(X)), np.array(y)
train = rng.random(len(y)) < 0.5
centroids = np.array([X[train & (y == c)].mean(axis=0) for c in range(3)])
pred = np.argmin(((X[~train, None, :] - centroids) ** 2).sum(axis=2), axis=1)
print(f"{len(y)} examples, {train.sum()} for training: accuracy {np.mean(pred == y[~train]):.2f} on {len(pred)} held out")
