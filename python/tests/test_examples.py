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
