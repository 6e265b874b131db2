"""Compiled kernels for the 500 Hz paths and the MPC update: numba over plain-Python source.

A kernel is ordinary Python on floats, tuples and numpy arrays, written in the subset
numba compiles (no dataclasses, no exceptions caught by class). :func:`njit` compiles it
(nopython mode, cached on disk next to the module, so a process after the first loads it
in milliseconds); the plain function stays reachable as ``kernel.py_func`` (tests run both
and compare). The shared formulas a kernel calls (leg kinematics, rotations, the legs'
gravity torques, the feet in world) are marked :func:`jitable`: called from Python they
are the plain functions, at Python's speed and with no dispatch; called from a kernel
they are compiled into it. One source for both.

Without numba, both decorators return the function itself: the same results, the kernels
some ten times slower, with one warning.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import logging
import os
import pathlib
import sys

import numpy as np

#: True when the kernels run compiled (numba is installed; it is imported at the first
#: kernel call, so that a process that calls none, e.g. one that only reads scenarios or
#: logs, does not pay its 1.5 s import).
COMPILED = importlib.util.find_spec("numba") is not None

_warned = False
#: numba, once a kernel has been called; the jitable formulas waiting for it; the kernels
#: not yet handed to numba, in the order they were declared.
_numba = None
_pending_jitables: list = []
_pending_kernels: list = []


def _numba_module():
    """numba, imported on first use, with every jitable formula declared so far
    registered with it."""
    global _numba
    if _numba is None:
        import numba
        from numba.extending import register_jitable

        for fn in _pending_jitables:
            register_jitable(fn)
        _pending_jitables.clear()
        globals()["_SourcesLocator"] = _sources_locator(numba)
        _numba = numba
    return _numba


def _sources_locator(numba):
    """numba's cache locator under ``config.CACHE_DIR``, with the checkout's path left out
    (numba's own keys the folder on it): :func:`cache_dir` already names the folder by the
    hash of every core source, and numba names the file by module, kernel and line and
    checks the source's content hash, so two clones, venvs or non-editable installs of
    one version share their compiled kernels."""
    from numba.core import caching

    # (named with a leading underscore before numba 0.62)
    base = getattr(caching, "UserProvidedCacheLocator", None) or getattr(
        caching, "_UserProvidedCacheLocator")

    class _SourcesLocator(base):
        def __init__(self, py_func, py_file):
            super().__init__(py_func, py_file)
            self._cache_path = numba.config.CACHE_DIR

    return _SourcesLocator


class _Kernel:
    """A kernel until its first call: then it and every kernel declared before it become
    numba dispatchers, which replace it in its module and in every ``drake_qmpc`` module
    that imported it (a kernel calling another by name sees the dispatcher, as numba
    needs; a Python caller calls the dispatcher directly)."""

    def __init__(self, fn, fastmath):
        functools.update_wrapper(self, fn)
        self.py_func = fn
        self.fastmath = fastmath
        self.dispatcher = None
        _pending_kernels.append(self)

    def __call__(self, *args):
        if self.dispatcher is None:
            while _pending_kernels:
                _pending_kernels.pop(0)._declare()
        return self.dispatcher(*args)

    def _declare(self) -> None:
        numba = _numba_module()
        fn = self.py_func
        path = cache_dir()
        if path is None:
            self.dispatcher = numba.njit(fastmath=self.fastmath)(fn)
        else:
            # numba keys its cache on the kernel's own file, not on the jitable formulas
            # it inlines from other files: the folder is keyed on every core source
            # instead, so an edit anywhere under core/ compiles afresh. CACHE_DIR is set
            # only while the kernel is declared (its cache locator is chosen then).
            # The locator (numba >= 0.62 reads CACHE_LOCATOR_CLASSES; an older one keeps
            # its own, keyed on the source's folder) files the kernel by module name, not
            # by the path of the checkout: every install of the same sources shares one
            # compiled copy.
            saved = numba.config.CACHE_DIR, getattr(numba.config, "CACHE_LOCATOR_CLASSES", "")
            numba.config.CACHE_DIR = path
            numba.config.CACHE_LOCATOR_CLASSES = f"{__name__}._SourcesLocator"
            try:
                self.dispatcher = numba.njit(cache=True, fastmath=self.fastmath)(fn)
            finally:
                numba.config.CACHE_DIR, numba.config.CACHE_LOCATOR_CLASSES = saved
        # Every module that holds this kernel by name (its own, and those that imported
        # it) calls the dispatcher from now on, not this wrapper (~2 us a call).
        for module in [fn.__globals__] + [vars(m) for n, m in list(sys.modules.items())
                                          if n.startswith("drake_qmpc") and m is not None]:
            for name, value in list(module.items()):
                if value is self:
                    module[name] = self.dispatcher


def njit(fn, *, fastmath=False):
    """``fn`` compiled by numba at its first call (cached on disk: :func:`cache_dir`), or
    ``fn`` itself without numba.

    Args:
        fn: the kernel, plain Python.
        fastmath: numba's ``fastmath``: False (IEEE order, the default) or a set of LLVM
            flags; ``{"reassoc"}`` lets LLVM vectorize a sum (the dense factorizations of
            :mod:`drake_qmpc.core.kkt`). The result differs from ``fn``'s by rounding
            only, and is the same on every call of one compiled kernel.
    """
    if not COMPILED:
        global _warned
        if not _warned:
            _warned = True
            logging.getLogger("drake_qmpc").warning(
                "numba is not installed: the 500 Hz estimator kernels and the MPC update "
                "run as plain Python (same results, 10-1000x slower); pip install numba")
        return fn
    return _Kernel(fn, fastmath)


@functools.lru_cache(maxsize=1)
def cache_dir() -> str | None:
    """The folder of the compiled kernels: ``$NUMBA_CACHE_DIR`` (or
    ``$XDG_CACHE_HOME``, ``~/.cache``) ``/drake_qmpc/<hash of drake_qmpc/core's sources>``;
    None (compile in memory, every process) if it cannot be written."""
    core = pathlib.Path(__file__).resolve().parent
    digest = hashlib.sha1()
    for src in sorted(core.glob("*.py")):
        digest.update(src.name.encode())
        digest.update(src.read_bytes())
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"))
    path = os.path.join(base, "drake_qmpc", f"kernels-{digest.hexdigest()[:16]}")
    try:
        os.makedirs(path, exist_ok=True)
        probe = os.path.join(path, f".probe-{os.getpid()}")
        with open(probe, "w"):
            pass
        os.remove(probe)
    except OSError:
        return None
    return path


def jitable(fn):
    """``fn`` (a plain-Python formula) made callable from compiled kernels (numba's
    ``register_jitable``, once numba is imported); from Python it stays ``fn`` itself."""
    if not COMPILED:
        return fn
    if _numba is None:
        _pending_jitables.append(fn)
        return fn
    from numba.extending import register_jitable

    return register_jitable(fn)


def writable(a, dtype=np.float64):
    """``a`` as a writable array of ``dtype`` (a copy if it is read-only, as a Drake
    Context's values and the MPC's immutable values are): one type signature per kernel,
    so one cache load per process."""
    a = np.asarray(a, dtype=dtype)
    return a if a.flags.writeable else a.copy()
