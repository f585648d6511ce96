# SPDX-License-Identifier: GPL-3.0-or-later
"""Oracle of test_kurtogram: the fast kurtogram of include/rebsim/kurtogram.h computed again with
numpy and scipy (scipy.signal.firwin for the prototypes, scipy.signal.lfilter for the filters,
scipy.signal.hilbert for level 0), written from the header's definitions, and compared with the map
that the C library produced. argv: signal.f64 map.f64 levels [criterion: kurtosis (default) or
envelope]. Exit 0 passed, 1 failed, 77 skipped."""
import sys

try:
    import numpy as np
    import scipy.signal as ss
except ImportError as e:  # pragma: no cover
    from oracle_skip import missing

    missing("%s (Debian python3-numpy, python3-scipy)" % e)

SKIP = 16


def kurt(c, floor):
    c = c[SKIP:]
    c = c - c.mean()
    p = np.abs(c) ** 2
    m2 = p.mean()
    if not m2 > floor:
        return 0.0
    return float(np.mean(p * p) / m2 ** 2 - 2.0)


def envspec(c, floor, n_record, fs, es_max_hz=0.0):
    e = np.abs(c[SKIP:]) ** 2
    if not e.mean() > floor:
        return 0.0
    p = np.abs(np.fft.rfft(e - e.mean())) ** 2
    kmax = len(e) // 2
    if es_max_hz > 0:
        kmax = min(kmax, int(np.floor(es_max_hz * n_record / fs)))
    B = 32
    blocks = kmax // B
    if blocks == 0:
        return 0.0
    q = p[1:1 + blocks * B].reshape(blocks, B)
    q = q / q.mean(axis=1, keepdims=True)
    return float((B + 1) / B * np.mean(q * q) - 2.0)


def filters():
    p = ss.firwin(17, 0.4)            # cut-off 0.4 x Nyquist = 0.2 cycles/sample, Hamming
    q = ss.firwin(25, 0.8 / 3.0)      # 0.4/3 cycles/sample
    i, j = np.arange(17), np.arange(25)
    h = [p * np.exp(2j * np.pi * i / 8.0), p * np.exp(2j * np.pi * 3.0 * i / 8.0)]
    t = [q * np.exp(2j * np.pi * j * (1.0 / 12.0 + b / 6.0)) for b in range(3)]
    return h, t


def kurtogram(x, levels, crit="kurtosis", fs=1.0):
    n_record = len(x)
    value = (lambda c, fl: envspec(c, fl, n_record, fs)) if crit == "envelope" else kurt
    x = x - x.mean()
    floor = 1e-30 * np.mean(x * x)
    h, t = filters()
    z = ss.hilbert(x)
    rows = {0: {0: value(z, floor)}}
    log2_3 = np.log2(3.0)

    def node(s, d, p):
        if d + 2 <= levels:
            for b in range(3):
                y = ss.lfilter(t[b], 1.0, s)[2::3][: len(s) // 3]
                rows.setdefault(d + log2_3, {})[3 * p + b] = value(y, floor)
        if d == levels:
            return
        for side in range(2):
            y = ss.lfilter(h[side], 1.0, s)[1::2][: len(s) // 2]
            if side == 1:
                y = y * (-1.0) ** np.arange(len(y))
            rows.setdefault(d + 1, {})[2 * p + side] = value(y, floor)
            node(y, d + 1, 2 * p + side)

    node(z, 0, 0)
    out = []
    for lev in sorted(rows):
        r = rows[lev]
        out.extend(r[b] for b in range(len(r)))
    return np.array(out)


def main():
    x = np.fromfile(sys.argv[1], dtype="<f8")
    got = np.fromfile(sys.argv[2], dtype="<f8")
    levels = int(sys.argv[3])
    want = kurtogram(x, levels, sys.argv[4] if len(sys.argv) > 4 else "kurtosis")
    if want.size != got.size:
        print("FAIL: %d cells from C, %d from numpy" % (got.size, want.size))
        return 1
    err = np.abs(got - want)
    tol = 1e-9 + 1e-9 * np.abs(want)
    worst = int(np.argmax(err / tol))
    print("kurtogram oracle: %d cells, max |C - numpy| = %.3g (cell %d: C %.17g, numpy %.17g)"
          % (want.size, err.max(), worst, got[worst], want[worst]))
    if np.any(err > tol):
        print("FAIL: %d cells differ beyond 1e-9 (relative + absolute)" % int(np.sum(err > tol)))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
