# SPDX-License-Identifier: GPL-3.0-or-later
"""The Python examples run from the project folder and print what they promise."""
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def run_example(name, *args, cwd=ROOT):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"), MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "python" / name), *map(str, args)],
                       capture_output=True, text=True, env=env, cwd=cwd)
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def test_classifier_dataset():
    out = run_example("classifier_dataset.py")
    m = re.search(r"120 examples, (\d+) for training: accuracy ([0-9.]+) on (\d+) held out", out)
    assert m, out
    assert float(m.group(2)) >= 0.8  # outer / inner / ball told apart by their envelope orders
    code = (ROOT / "examples" / "python" / "classifier_dataset.py").read_text().split('"""')[2]
    assert len([ln for ln in code.splitlines() if ln.strip()]) <= 20  # "a classifier in 20 lines"


def test_paper_case(tmp):
    out = run_example("paper_case.py", tmp / "fig")
    assert "82 impacts, mean period 0.0123 s" in out
    assert "envelope order spectrum, pregenerated markers: peak at order 4.88" in out
    assert "markers: pregenerated 82, shaft 16, bearing 8" in out
    for f in ("fig06_trimmed_pulses", "fig13_signal_speed", "fig14_spectrum_mask", "fig15_envelope_spectrum",
              "fig19_marker_speed", "fig21_order_spectra"):
        png = tmp / "fig" / f"{f}.png"
        assert png.stat().st_size > 20000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f
