"""The compiled path's loader: numba's ``njit`` with ``cache=True`` and no ``fastmath``, or nothing.

Every compiled kernel of the package (``tuken/plant/_kernels.py``, ``tuken/ident/_kernels.py``)
is a one-to-one mirror of a Python block, and the Python block stays the reference.  When
numba cannot be imported (not installed, an unsupported platform) or ``TUKEN_REFERENCE=1`` is
set, :data:`AVAILABLE` is False, the kernels are never called and the reference path runs;
the first hook that wanted the compiled path warns once (:func:`warn_unavailable`).

Compiled machine code is cached on disk next to the sources (numba's ``__pycache__``, or
``NUMBA_CACHE_DIR``): every later process -- pytest workers, notebook kernels, campaign
workers -- loads it instead of compiling again, as long as the source file is unchanged.
"""
from __future__ import annotations

import contextlib
import os
import warnings

__all__ = ["AVAILABLE", "njit", "enabled", "warn_unavailable", "reference_path", "call", "REASON"]

REASON = ""
try:                                    # pragma: no branch
    if os.environ.get("TUKEN_REFERENCE", "") not in ("", "0"):
        raise ImportError("TUKEN_REFERENCE is set")
    import numba as _numba
    AVAILABLE = True
except Exception as exc:                 # ImportError, or a broken llvmlite
    _numba = None
    AVAILABLE = False
    REASON = f"{type(exc).__name__}: {exc}"

_warned = [False]
_forced = [0]


@contextlib.contextmanager
def reference_path():
    """Within the block, every hook takes the Python reference path (cells built inside it too).

    Yields
    ------
    None
    """
    _forced[0] += 1
    try:
        yield
    finally:
        _forced[0] -= 1


def njit(fn):
    """``numba.njit(cache=True)`` (no fastmath: the kernels must give the reference's bits),
    or the plain Python function when numba is not available.

    Parameters
    ----------
    fn : callable

    Returns
    -------
    callable
    """
    if _numba is None:
        return fn
    return _numba.njit(cache=True, fastmath=False, nogil=True)(fn)


def warn_unavailable() -> None:
    """Warn once per process that the compiled path cannot load (the reference path runs)."""
    if not _warned[0] and REASON and "TUKEN_REFERENCE" not in REASON:
        _warned[0] = True
        warnings.warn(f"tuken: the compiled simulation core is not available ({REASON}); "
                      "running the Python reference path", RuntimeWarning, stacklevel=3)


def enabled(fast: bool | None = None) -> bool:
    """Whether a hook takes the compiled path.

    Parameters
    ----------
    fast : bool or None
        True/None: the compiled path when it is available (None is the default); False:
        the reference path.

    Returns
    -------
    bool
    """
    if fast is False or _forced[0] or os.environ.get("TUKEN_REFERENCE", "") not in ("", "0"):
        return False
    if not AVAILABLE:
        warn_unavailable()
        return False
    return True


_ready: set = set()


@contextlib.contextmanager
def _compile_lock():
    """One process at a time compiles (the others then load its cache instead of compiling too)."""
    try:
        import fcntl
    except ImportError:                 # pragma: no cover - not POSIX
        yield
        return
    import tempfile
    path = os.path.join(tempfile.gettempdir(), f"tuken-numba-{os.getuid() if hasattr(os, 'getuid') else 0}.lock")
    with open(path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def call(kernel, *args):
    """Call a compiled kernel; its first call in a process holds a lock across processes.

    Two pytest workers, or two campaign workers, that start at once on a fresh clone would
    both compile the same kernels; under the lock the second one finds the first one's cache
    on disk and loads it.

    Parameters
    ----------
    kernel : numba dispatcher
    *args
        Its arguments.

    Returns
    -------
    object
        What the kernel returns.
    """
    if kernel in _ready:
        return kernel(*args)
    with _compile_lock():
        out = kernel(*args)
    _ready.add(kernel)
    return out
