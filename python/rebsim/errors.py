# SPDX-License-Identifier: GPL-3.0-or-later
"""Errors of the rebsim package.

Every failure of a library call raises a RebsimError carrying the library's return code (``code``,
a negative REB_E* value of include/rebsim/error.h, and its name ``code_name``) and the one-line
message reb_last_error() gave (``message``). Each code has its own subclass, which also derives
from the matching built-in exception where one fits, so ``except ValueError`` catches an invalid
parameter as well as ``except rebsim.InvalidParameterError``.
"""


class LibraryNotFoundError(ImportError):
    """librebsim could not be found or loaded; the message names every place looked at."""


class RebsimError(Exception):
    """A library call failed: ``code`` (negative REB_E*), ``code_name`` ("EINVAL", ...), ``message``."""
    code = 0
    code_name = "E?"

    def __init__(self, message, code=None):
        super().__init__(message)
        self.message = message
        if code is not None:
            self.code = code


class InvalidParameterError(RebsimError, ValueError):
    """REB_EINVAL (-1): a parameter is out of its valid range (NaN, negative, impossible)."""
    code, code_name = -1, "EINVAL"


class OutOfMemoryError(RebsimError, MemoryError):
    """REB_ENOMEM (-2): an allocation failed or a size computation overflowed."""
    code, code_name = -2, "ENOMEM"


class FileError(RebsimError, OSError):
    """REB_EIO (-3): a file could not be opened, read, written or renamed."""
    code, code_name = -3, "EIO"

    def __init__(self, message, code=None):  # OSError's own argument handling is not wanted
        RebsimError.__init__(self, message, code)

    def __str__(self):
        return self.message


class FormatError(RebsimError, ValueError):
    """REB_EFORMAT (-4): a file was read but its content is malformed or truncated."""
    code, code_name = -4, "EFORMAT"


class RangeError(RebsimError, ValueError):
    """REB_ERANGE (-5): a request lies outside the data available."""
    code, code_name = -5, "ERANGE"


class NoDataError(RebsimError, LookupError):
    """REB_ENODATA (-6): the input holds nothing usable (empty file, no hit found, unknown name)."""
    code, code_name = -6, "ENODATA"


class UnsupportedError(RebsimError, NotImplementedError):
    """REB_EUNSUPPORTED (-7): a valid request this build or file type cannot serve."""
    code, code_name = -7, "EUNSUPPORTED"


class InternalError(RebsimError, RuntimeError):
    """REB_EINTERNAL (-8): a library that rebsim calls failed unexpectedly (FFTW plan, PLplot)."""
    code, code_name = -8, "EINTERNAL"


class CanceledError(RebsimError):
    """REB_ECANCELED (-9): a long call stopped because its cancel callback asked it to."""
    code, code_name = -9, "ECANCELED"


#: the subclass of each return code
BY_CODE = {c.code: c for c in (InvalidParameterError, OutOfMemoryError, FileError, FormatError, RangeError,
                               NoDataError, UnsupportedError, InternalError, CanceledError)}


def error_from_code(code, message):
    """The exception for a library return code (RebsimError itself for an unknown code)."""
    cls = BY_CODE.get(code)
    if cls is None:
        e = RebsimError(message, code)
        e.code_name = f"E{code}"
        return e
    return cls(message)
