# SPDX-License-Identifier: GPL-3.0-or-later
"""Entry point of the Python tests for ctest (tests/CMakeLists: `python3 python/tests/run.py`).

Exits 77 (ctest: skipped) with the reason when this interpreter lacks numpy or pytest (Debian:
python3-numpy, python3-pytest; scripts/install-deps.sh installs them) - or 1 (failed) when
REB_REQUIRE_ORACLES=1, as `make test` sets after installing them (tests/support/oracle_skip.py) -
else runs pytest on this folder and returns its status.
"""
import os
import sys

missing = []
for mod in ("numpy", "pytest"):
    try:
        __import__(mod)
    except ImportError:
        missing.append(mod)
if missing:
    if os.environ.get("REB_REQUIRE_ORACLES") == "1":
        print(f"FAILED: {sys.executable} lacks {', '.join(missing)}, and REB_REQUIRE_ORACLES=1 (make test)")
        sys.exit(1)
    print(f"skipped: {sys.executable} lacks {', '.join(missing)} (Debian: apt-get install "
          f"{' '.join('python3-' + m for m in missing)}; or run these tests with /usr/bin/python3)")
    sys.exit(77)

import pytest  # noqa: E402

here = os.path.dirname(os.path.abspath(__file__))
args = sys.argv[1:] or ["-q"]
paths = [] if any(os.path.exists(a.split("::")[0]) for a in args) else [here]  # test files given: only those
sys.exit(pytest.main([*paths, "-p", "no:cacheprovider", "--rootdir", here, *args]))
