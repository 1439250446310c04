"""Numba compilation with its on-disk cache in a per-user folder, never beside the sources.

Numba's ``cache=True`` normally writes into a ``__pycache__`` folder next to the module,
that is into the clone or into site-packages. :func:`cached_njit` compiles the same way
but keeps the cache in :func:`cache_dir`: ``$NUMBA_CACHE_DIR`` when the user set it,
otherwise ``$XDG_CACHE_HOME/labkit/numba`` (``~/.cache/labkit/numba`` when
``XDG_CACHE_HOME`` is unset). When that folder cannot be created, functions are
compiled afresh in each process and nothing is written.

Numba checks a cached function against its own source file only. The rig's kernel
calls the control law of another module, so the folder's last part is a hash of every
module with compiled code (:data:`COMPILED_MODULES`): editing any of them starts a new
cache instead of loading stale machine code.
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import numba
from numba.core import config

#: The modules holding functions compiled with :func:`cached_njit`, relative to the package.
COMPILED_MODULES = ("law.py", "rig/kernel.py")


@functools.cache
def _sources_hash() -> str:
    """Short hash of the sources of :data:`COMPILED_MODULES`."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for name in COMPILED_MODULES:
        digest.update(name.encode())
        digest.update((root / name).read_bytes())
    return digest.hexdigest()[:16]


def cache_dir() -> Path:
    """The folder numba's cache of labkit's compiled functions goes to.

    Returns
    -------
    Path
        ``<base>/labkit-<hash of the compiled modules>``, with base ``$NUMBA_CACHE_DIR`` if
        set, else ``$XDG_CACHE_HOME/labkit/numba`` or ``~/.cache/labkit/numba``.
    """
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        base = Path(user)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "labkit" / "numba"
    return base / f"labkit-{_sources_hash()}"


@contextmanager
def _numba_cache_dir(path: Path) -> Iterator[None]:
    """Point numba's cache at ``path`` while a function is decorated (numba reads it then)."""
    old = config.CACHE_DIR
    config.CACHE_DIR = str(path)
    try:
        yield
    finally:
        config.CACHE_DIR = old


def cached_njit(fn: Callable | None = None, **options: Any) -> Any:
    """``numba.njit`` with the on-disk cache in :func:`cache_dir` (a decorator).

    Parameters
    ----------
    fn : callable, optional
        The function (when used as ``@cached_njit`` without arguments).
    **options
        Passed to ``numba.njit`` (e.g. ``inline="always"``); ``cache`` is set here.

    Returns
    -------
    numba dispatcher, or a decorator making one
    """

    def decorate(f: Callable) -> Any:
        path = cache_dir()
        try:
            path.mkdir(parents=True, exist_ok=True)
            tempfile.TemporaryFile(dir=path).close()
        except OSError:  # no writable cache: compile in each process, write nothing
            return numba.njit(cache=False, **options)(f)
        with _numba_cache_dir(path):
            return numba.njit(cache=True, **options)(f)

    return decorate(fn) if fn is not None else decorate
