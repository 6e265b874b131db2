"""Ctrl-C (SIGINT) and SIGTERM as exceptions in the main thread, so that an interrupted or
terminated command unwinds as a failed one does: a run's staging folder is removed on the
way out (:class:`drake_qmpc.run.artifacts.StagedDir`) and nothing is left behind.

- :class:`Terminated`: what SIGTERM raises inside :func:`sigterm_raises`;
- :class:`Sigint`: Ctrl-C as Python's ``KeyboardInterrupt``, remembered (C++ code may turn
  it into an error of its own, or drop it: :func:`raise_if_interrupted` raises it again) and
  held where an interruption would do harm.

Light on purpose (no pydrake): ``qmpc`` installs them before anything heavy is imported.
"""

from __future__ import annotations

import _thread
import importlib.abc
import importlib.machinery
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Sigint", "Terminated", "raise_if_interrupted", "sigterm_raises"]

#: The installed :class:`Sigint` handlers, innermost last.
_INSTALLED: list[Sigint] = []


class Terminated(BaseException):
    """The process received SIGTERM (raised in the main thread by :func:`sigterm_raises`,
    as ``KeyboardInterrupt`` is for Ctrl-C).

    A ``BaseException``, as ``KeyboardInterrupt``, so that no ``except Exception`` swallows
    it on its way out.
    """


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


#: The SIGTERM received inside :func:`sigterm_raises`, if one was (its number).
_TERMINATED: list[int] = []


@contextmanager
def sigterm_raises() -> Iterator[None]:
    """Turn SIGTERM into :class:`Terminated` in the main thread for the duration of the block.

    So that a terminated run unwinds as an interrupted one does (the staging folder is
    removed). A ``Terminated`` that Python must drop (raised inside a finalizer, e.g.
    llvmlite's ``ObjectRef.__del__`` while numba loads its kernels) or that C++ code
    dropped is raised again by :func:`raise_if_interrupted`; another error leaving the block
    after a SIGTERM (compiled code turned it into its own) leaves it as ``Terminated``.
    Elsewhere than in the main
    thread (where no handler can be installed) this does nothing. The previous handler is
    restored on leaving.
    """
    if not _in_main_thread():
        yield
        return

    def handler(signum, frame):
        if not _TERMINATED:
            _TERMINATED.append(signum)
        raise Terminated(f"terminated by signal {signum}")

    hook = sys.unraisablehook

    def unraisable(info) -> None:
        # Dropped where Python must drop it: remembered (the handler noted it), raised by
        # the next raise_if_interrupted, between the phases or in the simulation's monitor.
        if info.exc_type is None or not issubclass(info.exc_type, Terminated):
            hook(info)

    previous = signal.signal(signal.SIGTERM, handler)
    sys.unraisablehook = unraisable
    try:
        yield
    except Terminated:
        raise
    except Exception as err:
        # Compiled code the signal interrupted may turn it into an error of its own
        # (numba's dispatcher, loading a cached kernel: "returned a result with an
        # exception set"): still a termination.
        if _TERMINATED:
            raise Terminated(f"terminated by signal {_TERMINATED[-1]}") from err
        raise
    finally:
        sys.unraisablehook = hook
        signal.signal(signal.SIGTERM, previous)
        _TERMINATED.clear()


class Sigint:
    """Ctrl-C in the main thread, within :meth:`installed`: ``KeyboardInterrupt``, as
    Python's default handler raises it, remembered in :attr:`seen` (C++ code calling Python
    may turn it into an error of its own: with :attr:`seen` it is still an interruption);
    within :meth:`held`, raised when the block ends.
    """

    def __init__(self):
        self.seen = False
        self._depth = 0  # of held() blocks
        self._pending = False

    def __call__(self, signum, frame) -> None:
        self.seen = True
        if self._depth:
            self._pending = True
        else:
            raise KeyboardInterrupt

    def _deliver_again(self) -> None:
        """SIGINT to the main thread again, if this handler is still the installed one."""
        if _INSTALLED and _INSTALLED[-1] is self:
            _thread.interrupt_main(signal.SIGINT)

    @contextmanager
    def installed(self) -> Iterator[Sigint]:
        """This object as the SIGINT handler in the block, and every extension module
        imported in it loaded :meth:`held`: pybind11 runs Python code as such a module
        initializes, and an interruption there fails the import (pydrake logs a CRITICAL
        failure) or aborts the process. Outside the main thread, where no handler can be
        installed, nothing changes. A Ctrl-C Python drops (raised in a weakref callback)
        is delivered again."""
        if not _in_main_thread():
            yield self
            return
        previous, hook = signal.signal(signal.SIGINT, self), sys.unraisablehook
        finder = _HeldExtensions(self)
        at = next((i for i, f in enumerate(sys.meta_path)
                   if f is importlib.machinery.PathFinder), len(sys.meta_path))
        sys.meta_path.insert(at, finder)

        def unraisable(info) -> None:
            # Raised where Python must drop it (a weakref callback, as an import's lock
            # has): deliver it again once out of there. Not from this hook: the handler
            # would run before the hook returns, and raise in it, where Python drops it
            # too (and prints it). A thread delivers it shortly after, if this block has
            # not ended by then.
            if info.exc_type is not None and issubclass(info.exc_type, KeyboardInterrupt):
                timer = threading.Timer(0.01, self._deliver_again)
                timer.daemon = True
                timer.start()
            else:
                hook(info)

        sys.unraisablehook = unraisable
        _INSTALLED.append(self)
        try:
            yield self
        finally:
            _INSTALLED.remove(self)
            sys.unraisablehook = hook
            sys.meta_path.remove(finder)
            signal.signal(signal.SIGINT, previous)

    @contextmanager
    def held(self) -> Iterator[None]:
        """A Ctrl-C in the block (the outermost, if nested) raises ``KeyboardInterrupt``
        when it ends, not inside it."""
        self._depth += 1
        try:
            yield
        finally:
            self._depth -= 1
        if self._pending and not self._depth:
            self._pending = False
            raise KeyboardInterrupt


class _HeldExtensions(importlib.abc.MetaPathFinder):
    """The path finder (placed before it: the same specs), an extension module's loader
    wrapped to load within ``sigint.held()``."""

    def __init__(self, sigint: Sigint):
        self._sigint = sigint

    def find_spec(self, name, path, target=None):
        spec = importlib.machinery.PathFinder.find_spec(name, path, target)
        if spec is not None and isinstance(spec.loader, importlib.machinery.ExtensionFileLoader):
            spec.loader = _HeldLoader(spec.loader, self._sigint)
        return spec


class _HeldLoader(importlib.abc.Loader):
    """An extension module's loader, loading within ``sigint.held()`` (the rest its own)."""

    def __init__(self, loader, sigint: Sigint):
        self._loader, self._sigint = loader, sigint

    def __getattr__(self, name):
        return getattr(self._loader, name)

    def create_module(self, spec):
        with self._sigint.held():
            return self._loader.create_module(spec)

    def exec_module(self, module):
        with self._sigint.held():
            self._loader.exec_module(module)


def raise_if_interrupted() -> None:
    """Raise ``KeyboardInterrupt`` if a Ctrl-C came (to an installed :class:`Sigint`) and
    the code is still running: C++ code calling Python dropped it (pybind11 tries the next
    overload when a conversion raises, and its Eigen casters import scipy.sparse on first
    use); :class:`Terminated` likewise for a SIGTERM inside :func:`sigterm_raises`. Called
    between the phases of a run, where no code has caught one on purpose (``qmpc drive``
    stops at a Ctrl-C, and does not call this)."""
    if _TERMINATED:
        raise Terminated(f"terminated by signal {_TERMINATED[-1]}")
    if _INSTALLED and _INSTALLED[-1].seen:
        raise KeyboardInterrupt
