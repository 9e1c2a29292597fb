"""``numba.njit(cache=True)`` that still imports where numba finds nowhere to cache.

numba picks the cache directory of a ``cache=True`` function when the function is
decorated (``NUMBA_CACHE_DIR``, the source's ``__pycache__``, the user cache directory)
and raises ``RuntimeError: cannot cache function ...: no locator available`` if none is
writable, which made ``import suspension_env`` fail for a read-only install with no
writable home (a service account, a container).  :func:`njit_cached` then caches in a
per-user temporary directory instead or, if that is not usable either, does not cache,
and says so once per process (a :class:`RuntimeWarning`).
"""

from __future__ import annotations

import functools
import os
import stat
import tempfile
import warnings

import numba

_warned = False


def _warn_once(message: str) -> None:
    global _warned
    if not _warned:
        _warned = True
        # stacklevel 3: the decorated function's line in the kernel module
        warnings.warn(f"suspension_env: {message}", RuntimeWarning, stacklevel=3)


@functools.cache
def _fallback_dir() -> tuple[str | None, str]:
    """``(directory, "")`` for the per-user temporary cache directory, or ``(None, why)``
    where it cannot be created or another user could write to it (numba's cache files
    are pickles: loading one that someone else wrote would run their code)."""
    uid = os.getuid() if hasattr(os, "getuid") else None
    name = f"suspension_env-numba-{uid if uid is not None else 'user'}"
    path = os.path.join(tempfile.gettempdir(), name)
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        st = os.lstat(path)
    except OSError as e:
        return None, f"{path} cannot be created ({e.strerror or e})"
    if not stat.S_ISDIR(st.st_mode) or (uid is not None and (st.st_uid != uid
                                                            or st.st_mode & 0o022)):
        return None, f"{path} is not a directory owned by and writable only by this user"
    return path, ""


def _no_locator(e: RuntimeError) -> bool:
    return "no locator available" in str(e)


def njit_cached(**options):
    """``numba.njit(cache=True, **options)``; where numba finds no writable cache
    directory, the same kernel cached in :func:`_fallback_dir` or, failing that, not
    cached (one warning per process either way)."""

    def decorate(func):
        try:
            return numba.njit(cache=True, **options)(func)
        except RuntimeError as e:
            if not _no_locator(e):
                raise
        why = ("numba found no writable cache directory (NUMBA_CACHE_DIR, the package's "
               "__pycache__, the user cache directory)")
        path, reason = _fallback_dir()
        if path is not None:
            # numba reads config.CACHE_DIR when it picks the locator, i.e. right here;
            # restored so that other packages' kernels are not redirected
            saved, numba.config.CACHE_DIR = numba.config.CACHE_DIR, path
            try:
                kernel = numba.njit(cache=True, **options)(func)
            except RuntimeError as e:
                if not _no_locator(e):
                    raise
                reason = f"numba cannot write to {path}"
            else:
                _warn_once(f"{why}; caching compiled kernels in {path} instead "
                           "(set NUMBA_CACHE_DIR to choose the directory)")
                return kernel
            finally:
                numba.config.CACHE_DIR = saved
        _warn_once(f"{why} and {reason}; compiled kernels are not cached, every process "
                   "compiles them again (set NUMBA_CACHE_DIR to a writable directory)")
        return numba.njit(**options)(func)

    return decorate
