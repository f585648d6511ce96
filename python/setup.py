# SPDX-License-Identifier: GPL-3.0-or-later
"""Build hook: copy the shared library into the package when it is installed.

The library is $REBSIM_LIBRARY, else ../build/librebsim.so (made by `make build`). Without either
the package is installed alone and finds an installed librebsim (pkg-config, the dynamic linker)
at import time (rebsim/_lib.py)."""
import os
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent


class build_py_with_library(build_py):
    def run(self):
        super().run()
        src = os.environ.get("REBSIM_LIBRARY") or str(HERE.parent / "build" / "librebsim.so")
        if os.path.exists(src):
            dst = Path(self.build_lib) / "rebsim" / "librebsim.so"
            shutil.copyfile(os.path.realpath(src), dst)
            print(f"rebsim: bundled {os.path.realpath(src)} as {dst}")
        else:
            print(f"rebsim: {src} not found: the package will look for an installed librebsim at import")


setup(cmdclass={"build_py": build_py_with_library})
