# SPDX-License-Identifier: GPL-3.0-or-later
"""What an oracle script does when a module it needs (numpy, scipy, h5py) is missing: it skips
(exit 77, ctest: skipped) with the reason, unless REB_REQUIRE_ORACLES=1, which `make test` sets
because scripts/install-deps.sh has installed every module: then a missing module is a broken
set-up that a skip would hide, and the script fails (exit 1)."""
import os
import sys


def missing(what):
    if os.environ.get("REB_REQUIRE_ORACLES") == "1":
        print("FAILED: %s, and REB_REQUIRE_ORACLES=1 (make test: scripts/install-deps.sh installs it)" % what)
        sys.exit(1)
    print("skipped: %s" % what)
    sys.exit(77)
