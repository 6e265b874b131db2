"""Compiled kernels for the 500 Hz paths: numba's ``njit`` over plain-Python source.

A kernel here is ordinary Python on floats, tuples and numpy arrays, written in the subset
numba compiles (no dataclasses, no exceptions caught by class). :func:`njit` compiles it
(nopython mode, cached on disk next to the module, so a process after the first loads it
in milliseconds); the plain function stays reachable as ``kernel.py_func`` (tests run both
and compare). Without numba, :func:`njit` returns the function itself: the same results,
some ten times slower, with one warning.

A kernel may call only other kernels (functions passed through :func:`njit`): the shared
formulas (leg kinematics, rotations, gravity torques) are compiled from their one source,
:func:`compiled`.
"""

from __future__ import annotations

import logging

try:
    import numba
except ImportError:  # pragma: no cover (numba is a dependency; a platform without wheels)
    numba = None

#: True when the kernels run compiled.
COMPILED = numba is not None

_warned = False


def njit(fn):
    """``fn`` compiled by numba (cached on disk), or ``fn`` itself without numba."""
    if numba is None:
        global _warned
        if not _warned:
            _warned = True
            logging.getLogger("drake_qmpc").warning(
                "numba is not installed: the 500 Hz estimator kernels run as plain Python "
                "(same results, ~10x slower); pip install numba")
        return fn
    return numba.njit(cache=True)(fn)


_COMPILED: dict = {}


def compiled(fn):
    """The kernel of a shared plain-Python formula (one compiled twin per function)."""
    kernel = _COMPILED.get(fn)
    if kernel is None:
        kernel = _COMPILED[fn] = njit(fn)
    return kernel
