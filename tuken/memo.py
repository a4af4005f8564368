"""The on-disk cache of expensive results, keyed by a hash of the package's own files.

A reproduction (one comparison table of :mod:`tuken.reproduce`, or the whole scorecard) takes
from a fraction of a second to a minute.  The book's notebooks, the scorecard page and the tests
all need the same ones, in different processes: each result is computed once per version of the
package and then read back from ``$TUKEN_CACHE_DIR`` (default ``_build/.tuken_cache`` of the
project root).  The key, :func:`source_hash`, covers every file of the package (its code, printed
reference data, errata catalogue, schedule and cached campaign results), so a result is never
read back for code other than the code that computed it.  ``TUKEN_NO_CACHE=1`` turns the cache
off: everything is computed again and nothing is written.
"""
from __future__ import annotations

import hashlib
import json
import os
from contextlib import contextmanager
from pathlib import Path

__all__ = ["source_hash", "cache_dir", "enabled", "reading", "refreshing", "cached", "read_json", "write_json"]

_ROOT = Path(__file__).resolve().parent
_REFRESH = [False]


def source_hash() -> str:
    """SHA-256 (first 16 hex digits) over every file of the ``tuken`` package (bytecode aside).

    Any change to the package's code, its printed reference data, its errata catalogue, its
    schedule or its cached campaign results changes the key, so a cached result is never stale.
    Reading the package's files takes about 20 ms.
    """
    h = hashlib.sha256()
    for path in sorted(_ROOT.rglob("*")):
        if path.is_file() and path.suffix != ".pyc" and "__pycache__" not in path.parts:
            h.update(path.relative_to(_ROOT).as_posix().encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """``$TUKEN_CACHE_DIR``, or ``_build/.tuken_cache`` beside the package's folder."""
    base = os.environ.get("TUKEN_CACHE_DIR")
    return Path(base) if base else _ROOT.parent / "_build" / ".tuken_cache"


def enabled() -> bool:
    """False when ``TUKEN_NO_CACHE`` is set to anything but ``""`` or ``"0"``."""
    return os.environ.get("TUKEN_NO_CACHE", "") in ("", "0")


def reading() -> bool:
    """Whether a cached result may be read back: the cache is :func:`enabled` and no
    :func:`refreshing` block is active."""
    return enabled() and not _REFRESH[0]


@contextmanager
def refreshing():
    """Within the block, every cached result is computed again (and written, if :func:`enabled`)."""
    before, _REFRESH[0] = _REFRESH[0], True
    try:
        yield
    finally:
        _REFRESH[0] = before


def cached(path: Path, compute, encode, decode, refresh: bool = False):
    """``compute()``, or its result as an earlier call stored it at *path*.

    Parameters
    ----------
    path : Path
        The JSON file (under :func:`cache_dir`, its name holding :func:`source_hash`).
    compute : callable
        Computes the result when the file is absent, unreadable, or ``refresh`` is true.
    encode, decode : callable
        Result -> JSON-safe document, and back (``decode(encode(x))`` equal to ``x``).
    refresh : bool
        Compute again (inside :func:`refreshing`, so that cached parts are computed again too)
        and rewrite the file.

    Returns
    -------
    object
        The result; nothing is read or written when the cache is not :func:`enabled`.
    """
    if refresh:
        with refreshing():
            return cached(path, compute, encode, decode)
    if reading():
        data = read_json(path)
        if data is not None:
            try:
                return decode(data)
            except (KeyError, TypeError, ValueError):
                pass
    value = compute()
    if enabled():
        write_json(path, encode(value))
    return value


def read_json(path: Path):
    """The JSON document at *path*, or None if it is absent or unreadable (then it is recomputed)."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def write_json(path: Path, data) -> None:
    """Write *data* to *path* atomically (a temporary file renamed into place), so that a process
    reading concurrently sees either nothing or the whole document.  NaN is kept (``allow_nan``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(data, allow_nan=True), encoding="utf-8")
    tmp.replace(path)
