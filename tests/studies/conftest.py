"""Shared by the studies' tests: an in-process executor and one local Ray for the session."""

from concurrent.futures import Executor, Future

import pytest


class InProcess(Executor):
    """Runs each task at once in this process and counts them (stands in for Ray/Dask)."""

    def __init__(self):
        self.submitted = 0

    def submit(self, fn, /, *args, **kwargs):
        self.submitted += 1
        fut = Future()
        fut.set_result(fn(*args, **kwargs))
        return fut


@pytest.fixture(scope="session")
def ray_engine():
    """A local 2-CPU Ray (starting Ray is slow: one serves every test that needs it)."""
    pytest.importorskip("ray", reason="the cluster extra: pip install -e '.[cluster]'")
    from drake_qmpc.studies.engines import RayExecutor

    engine = RayExecutor(num_cpus=2)
    yield engine
    engine.shutdown()
