# SPDX-License-Identifier: GPL-3.0-or-later
"""Finding librebsim (environment variable, the build folder, a copy in an installed package,
pkg-config after `cmake --install`), the clear error naming every place when none is found, the
version, and the error classes of the REB_E* codes."""
import ctypes.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import rebsim
from rebsim import _lib

ROOT = Path(__file__).resolve().parents[2]
PY = sys.executable


def copy_package(dst):
    """The package alone, outside the source tree (so ../../build is not beside it)."""
    shutil.copytree(ROOT / "python" / "rebsim", dst / "rebsim", ignore=shutil.ignore_patterns("__pycache__",
                                                                                            "librebsim.so*"))
    return dst


def run_import(pkg_parent, env_extra, code="import rebsim; print(rebsim.LIBRARY_PATH)"):
    env = {k: v for k, v in os.environ.items() if k not in ("REBSIM_LIBRARY", "PYTHONPATH", "LD_LIBRARY_PATH")}
    env.update({"PYTHONPATH": str(pkg_parent), "PKG_CONFIG_PATH": "/nonexistent", **env_extra})
    return subprocess.run([PY, "-c", code], capture_output=True, text=True, env=env, cwd=pkg_parent)


def nothing_installed():
    if ctypes.util.find_library("rebsim"):
        return False
    r = subprocess.run(["pkg-config", "--exists", "rebsim"], capture_output=True) if shutil.which("pkg-config") \
        else None
    return r is None or r.returncode != 0


def test_found_in_the_build_folder_or_by_the_variable():
    assert Path(rebsim.LIBRARY_PATH).exists()
    if not os.environ.get("REBSIM_LIBRARY"):
        assert rebsim.LIBRARY_PATH == str(ROOT / "build" / "librebsim.so")


def test_not_found_names_every_place(tmp):
    if not nothing_installed():
        pytest.skip("a librebsim is installed on this machine: the 'not found' case cannot be made")
    copy_package(tmp)
    r = run_import(tmp, {})
    assert r.returncode != 0
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("rebsim.errors.LibraryNotFoundError: rebsim: librebsim not found; looked at")
    for part in ("$REBSIM_LIBRARY (not set)", "run `make build` in the project folder", "pkg-config rebsim",
                 "the dynamic linker's path"):
        assert part in last, part


def test_variable_errors_and_override(tmp):
    copy_package(tmp)
    r = run_import(tmp, {"REBSIM_LIBRARY": "/nonexistent/librebsim.so"})
    assert "REBSIM_LIBRARY=/nonexistent/librebsim.so: no such file" in r.stderr
    (tmp / "junk.so").write_bytes(b"not a library")
    r = run_import(tmp, {"REBSIM_LIBRARY": str(tmp / "junk.so")})
    assert re.search(r"REBSIM_LIBRARY=.*junk.so cannot be loaded", r.stderr)
    r = run_import(tmp, {"REBSIM_LIBRARY": rebsim.LIBRARY_PATH})
    assert r.returncode == 0 and r.stdout.strip() == rebsim.LIBRARY_PATH


def test_installed_library_found_by_pkg_config(tmp):
    if not shutil.which("cmake") or not shutil.which("pkg-config"):
        pytest.skip("cmake or pkg-config missing")
    build = Path(rebsim.LIBRARY_PATH).parent
    if not (build / "cmake_install.cmake").exists():
        pytest.skip(f"{build} is not a CMake build folder")
    r = subprocess.run(["cmake", "--install", str(build), "--prefix", str(tmp / "inst")], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    pc = next((tmp / "inst").glob("lib*/pkgconfig/rebsim.pc"))
    (tmp / "pkg").mkdir()
    copy_package(tmp / "pkg")
    r = run_import(tmp / "pkg", {"PKG_CONFIG_PATH": str(pc.parent)})
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().startswith(str(tmp / "inst"))


def test_pip_install_into_a_venv(tmp):
    """`pip install --no-build-isolation ./python` (Debian's python3-pip, python3-setuptools,
    python3-venv) bundles the library: the installed package imports from anywhere."""
    try:
        import ensurepip  # noqa: F401  (Debian: python3-venv)
        import setuptools  # noqa: F401
    except ImportError:
        if os.environ.get("REB_REQUIRE_ORACLES") == "1":  # make test: install-deps installed them
            pytest.fail("python3-venv or python3-setuptools missing, and REB_REQUIRE_ORACLES=1")
        pytest.skip("python3-venv or python3-setuptools missing")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    r = subprocess.run([PY, "-m", "venv", "--system-site-packages", str(tmp / "venv")], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    shutil.copytree(ROOT / "python", tmp / "src", ignore=shutil.ignore_patterns("__pycache__", "build",
                                                                                 "*.egg-info", "tests"))
    env["REBSIM_LIBRARY"] = rebsim.LIBRARY_PATH  # what setup.py bundles (else ../build/librebsim.so)
    r = subprocess.run([str(tmp / "venv" / "bin" / "pip"), "install", "--no-build-isolation", "--no-index",
                        "--no-deps", "-q", str(tmp / "src")], capture_output=True, text=True, env=env, cwd=tmp)
    assert r.returncode == 0, r.stdout + r.stderr
    env.pop("REBSIM_LIBRARY")
    r = subprocess.run([str(tmp / "venv" / "bin" / "python"), "-c",
                        "import rebsim; g = rebsim.generate(duration=0.2); print(rebsim.LIBRARY_PATH, len(g.impacts))"],
                       capture_output=True, text=True, env=env, cwd="/")
    assert r.returncode == 0, r.stderr
    path, n = r.stdout.split()
    assert "site-packages/rebsim/librebsim.so" in path and int(n) > 10


def test_version():
    assert rebsim.__version__ == _lib.reb_version().decode()
    text = (ROOT / "python" / "pyproject.toml").read_text()
    assert f'version = "{rebsim.__version__}"' in text
    cm = (ROOT / "CMakeLists.txt").read_text()
    assert re.search(r"project\(rebsim VERSION " + re.escape(rebsim.__version__), cm)


def test_error_classes():
    assert rebsim.InvalidParameterError.code == -1 and issubclass(rebsim.InvalidParameterError, ValueError)
    assert issubclass(rebsim.OutOfMemoryError, MemoryError) and issubclass(rebsim.FileError, OSError)
    for code, cls in rebsim.errors.BY_CODE.items():
        assert issubclass(cls, rebsim.RebsimError) and cls.code == code
        # the library's own description of each code
        assert _lib.reb_strerror(code).decode() not in ("unknown error", "")
    e = rebsim.errors.error_from_code(-99, "odd")
    assert type(e) is rebsim.RebsimError and e.code == -99 and str(e) == "odd"
    e = rebsim.errors.error_from_code(-3, "cannot open 'x'")
    assert isinstance(e, rebsim.FileError) and str(e) == "cannot open 'x'" and e.code_name == "EIO"
