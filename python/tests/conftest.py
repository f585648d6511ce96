# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared fixtures: the rebsim program (REB_CLI, else build/rebsim), the shared data folder
(REB_DATA_DIR, else ../shared/data from the project folder), a scratch folder per test."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))  # the package of this tree, whatever PYTHONPATH says


def _cli():
    p = os.environ.get("REB_CLI") or str(ROOT / "build" / "rebsim")
    return p if os.path.exists(p) else None


@pytest.fixture(scope="session")
def cli():
    p = _cli()
    if not p:
        pytest.skip("the rebsim program is not built (make build), or REB_CLI not set")
    return p


@pytest.fixture(scope="session")
def run_cli(cli):
    """run_cli(args..., check=True) -> CompletedProcess of `rebsim args...` (text)."""
    def run(*args, check=True):
        r = subprocess.run([cli, *map(str, args)], capture_output=True, text=True)
        if check and r.returncode != 0:
            raise AssertionError(f"rebsim {' '.join(map(str, args))} failed ({r.returncode}): {r.stderr}")
        return r
    return run


@pytest.fixture(scope="session")
def data_dir():
    d = os.environ.get("REB_DATA_DIR") or str(ROOT.parent / "shared" / "data")
    if not os.path.isdir(d):
        pytest.skip(f"skipped: the shared data folder {d} is absent")
    return Path(d)


@pytest.fixture
def tmp(tmp_path):
    return tmp_path


def load_json(path):
    with open(path) as f:
        return json.load(f)
