"""drake_qmpc.signals: SIGTERM raises Terminated inside its block only; Ctrl-C is remembered,
and held where asked."""

import os
import signal

import pytest

from drake_qmpc.signals import Sigint, Terminated, sigterm_raises


def _let_the_handler_run():
    for _ in range(1000):  # a handler runs between bytecodes of the main thread
        pass


def test_sigterm_raises_terminated_only_inside_the_block():
    seen = []

    def previous(signum, frame):
        seen.append(signum)

    before = signal.signal(signal.SIGTERM, previous)
    try:
        with pytest.raises(Terminated), sigterm_raises():
            assert signal.getsignal(signal.SIGTERM) is not previous
            os.kill(os.getpid(), signal.SIGTERM)
            _let_the_handler_run()
        assert signal.getsignal(signal.SIGTERM) is previous
        os.kill(os.getpid(), signal.SIGTERM)
        _let_the_handler_run()
        assert seen == [signal.SIGTERM]
    finally:
        signal.signal(signal.SIGTERM, before)


def test_ctrl_c_is_remembered_and_held_until_the_block_ends():
    sigint = Sigint()
    before = signal.getsignal(signal.SIGINT)
    with sigint.installed():
        assert signal.getsignal(signal.SIGINT) is sigint and not sigint.seen
        done = []
        with pytest.raises(KeyboardInterrupt), sigint.held():
            os.kill(os.getpid(), signal.SIGINT)
            _let_the_handler_run()
            done.append("the block ran to its end")
        assert done and sigint.seen
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            _let_the_handler_run()
    assert signal.getsignal(signal.SIGINT) is before


def test_a_dropped_ctrl_c_is_raised_again_between_phases():
    from drake_qmpc.signals import raise_if_interrupted

    raise_if_interrupted()  # none installed: nothing
    sigint = Sigint()
    with sigint.installed():
        raise_if_interrupted()  # none came
        try:
            os.kill(os.getpid(), signal.SIGINT)
            _let_the_handler_run()
        except KeyboardInterrupt:
            pass  # as pybind11 drops one in a type conversion
        with pytest.raises(KeyboardInterrupt):
            raise_if_interrupted()
    raise_if_interrupted()


def test_extension_modules_load_with_ctrl_c_held(monkeypatch):
    import importlib
    import sys

    sigint = Sigint()
    monkeypatch.delitem(sys.modules, "_decimal", raising=False)
    monkeypatch.delitem(sys.modules, "decimal", raising=False)
    with sigint.installed():
        module = importlib.import_module("_decimal")  # an extension module of the stdlib
    assert type(module.__loader__).__name__ == "_HeldLoader"
    assert module.__loader__.get_filename("_decimal") == module.__file__


def test_a_sigterm_inside_a_finalizer_is_raised_between_phases(capsys):
    """Python drops an exception raised in a finalizer (``__del__``): a SIGTERM that lands
    there (as in llvmlite's ``ObjectRef.__del__`` while numba loads its kernels, seen in CI)
    must still end the run."""
    import gc

    from drake_qmpc.signals import raise_if_interrupted

    class Finalized:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGTERM)
            _let_the_handler_run()  # the handler raises here, and Python drops it

    with pytest.raises(Terminated), sigterm_raises():
        Finalized()
        gc.collect()
        _let_the_handler_run()
        raise_if_interrupted()  # the next phase: raised here
    raise_if_interrupted()  # left the block: nothing pending
    assert "Exception ignored" not in capsys.readouterr().err


def test_a_sigterm_that_code_dropped_is_raised_again_between_phases():
    from drake_qmpc.signals import raise_if_interrupted

    with pytest.raises(Terminated), sigterm_raises():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            _let_the_handler_run()
        except Terminated:
            pass  # as C++ code calling Python may drop it
        raise_if_interrupted()


def test_a_ctrl_c_dropped_in_a_weakref_callback_is_raised_again_after_it_quietly(capsys):
    # Python drops an exception of a weakref callback into sys.unraisablehook. The Ctrl-C
    # comes again, raised once the hook has returned: not in the hook (where it would be
    # dropped a second time, with a traceback on stderr).
    import time
    import weakref

    class Referent:
        pass

    sigint = Sigint()
    with sigint.installed():
        referent = Referent()

        def callback(_):
            os.kill(os.getpid(), signal.SIGINT)
            _let_the_handler_run()

        ref = weakref.ref(referent, callback)
        del referent  # the callback runs, its KeyboardInterrupt is dropped
        assert sigint.seen and ref() is None
        with pytest.raises(KeyboardInterrupt):
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline:
                time.sleep(0.001)
    assert capsys.readouterr().err == ""
    # A Ctrl-C dropped just as the block ends is not delivered after it.
    sigint = Sigint()
    with sigint.installed():
        sys_hook = __import__("sys").unraisablehook
        sys_hook(type("Info", (), {"exc_type": KeyboardInterrupt})())
    time.sleep(0.05)


def test_an_error_that_code_made_of_a_sigterm_leaves_the_block_as_terminated():
    # numba's dispatcher, interrupted while it loads a cached kernel, raises SystemError
    # ("returned a result with an exception set") with the Terminated as its cause.
    with pytest.raises(Terminated) as info, sigterm_raises():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            _let_the_handler_run()
        except Terminated as err:
            raise SystemError("returned a result with an exception set") from err
    assert isinstance(info.value.__cause__, SystemError)
    # Without a SIGTERM an error is itself.
    with pytest.raises(ValueError), sigterm_raises():
        raise ValueError("not a signal")
