"""Engines: map a pure function ``spec -> row`` over many specs, locally or on Ray.

A study (``qmpc sweep``, ``qmpc tune``) submits picklable specs to an engine and collects
rows; it never knows where they ran. Two engines share one interface, that of a
``concurrent.futures.Executor`` (``submit(fn, *args) -> Future``, ``shutdown()``):

- ``local`` (the default): a pool of spawned local processes (:class:`ProcessPoolExecutor`).
- ``ray``: Ray tasks, one CPU each, on the cluster at ``address`` (``ray://HEAD:10001`` or
  ``HEAD:6379``, or ``auto`` for the one this machine belongs to), or on a local Ray started
  for the study with ``jobs`` CPUs when no address is given. The package must be importable
  on every node (install it there, as on the head).

Both return the same rows for the same specs: a run is a pure function of its spec.
"""

from __future__ import annotations

import multiprocessing
import os
import socket
from concurrent.futures import Executor, Future, ProcessPoolExecutor

from drake_qmpc.errors import ConfigError

ENGINES = ("local", "ray")


class RayExecutor(Executor):
    """A ``concurrent.futures.Executor`` over Ray tasks (one CPU each).

    Connects to ``address`` if given, else starts a local Ray with ``num_cpus`` CPUs
    (and shuts down on :meth:`shutdown` what it started, not an existing cluster, nor a
    Ray session already initialised in this process, which it reuses).
    """

    def __init__(self, address: str | None = None, num_cpus: int | None = None):
        try:
            import ray
        except ImportError:  # pragma: no cover - the [cluster] extra is not installed
            raise ConfigError("--engine ray needs Ray: pip install -e '.[cluster]'") from None
        self._ray = ray
        self._owns = False
        if not ray.is_initialized():
            env = {"env_vars": {"PYTHONPATH": os.environ["PYTHONPATH"]}} \
                if os.environ.get("PYTHONPATH") and address is None else None
            if address and address != "auto":
                _probe(address)
            try:
                if address:
                    ray.init(address=address, log_to_driver=False, runtime_env=env)
                else:
                    ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False,
                             runtime_env=env)
            except (ConnectionError, RuntimeError, ValueError, TimeoutError) as err:
                where = f"at --address {address}" if address else "(a local one)"
                raise ConfigError(f"--address: cannot connect to a Ray cluster {where}: "
                                  f"{' '.join(str(err).split())[:200]}") from None
            self._owns = True
        self._remote = {}

    @property
    def cpus(self) -> int:
        """The CPUs the cluster offers (>= 1)."""
        return max(1, int(self._ray.cluster_resources().get("CPU", 1)))

    def submit(self, fn, /, *args, **kwargs) -> Future:
        remote = self._remote.get(fn)
        if remote is None:
            remote = self._remote[fn] = self._ray.remote(num_cpus=1, max_retries=1)(fn)
        return remote.remote(*args, **kwargs).future()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()
        self._owns = False


def _probe(address: str, timeout: float = 5.0) -> None:
    """Fail fast (Ray's own connect retries for minutes) if nothing listens at a
    ``[ray://]HOST:PORT`` address."""
    hostport = address.split("://", 1)[-1].rstrip("/")
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit():
        raise ConfigError(f"--address: expected HOST:PORT, ray://HOST:PORT or auto, got "
                          f"{address!r}")
    try:
        with socket.create_connection((host or "127.0.0.1", int(port)), timeout=timeout):
            pass
    except OSError as err:
        raise ConfigError(f"--address: no Ray cluster answers at {address} "
                          f"({err.strerror or type(err).__name__})") from None


def make_engine(engine: str = "local", *, jobs: int = 2, address: str | None = None
                ) -> Executor:
    """The executor of an engine.

    Args:
        engine: ``"local"`` (processes) or ``"ray"``.
        jobs: local processes, or the CPUs of a local Ray (ignored with an ``address``).
        address: a Ray cluster's address (only with ``engine="ray"``).

    Raises:
        ConfigError: unknown engine, jobs < 1, an address without Ray, an unreachable
            address, Ray not installed.
    """
    if engine not in ENGINES:
        raise ConfigError(f"--engine: unknown engine {engine!r}; use one of {', '.join(ENGINES)}")
    if not isinstance(jobs, int) or jobs < 1:
        raise ConfigError(f"--jobs must be >= 1, got {jobs}")
    if engine == "local":
        if address:
            raise ConfigError("--address is for --engine ray (the local engine has no cluster)")
        # Spawned, not forked: forking a process that holds threads can deadlock the child.
        return ProcessPoolExecutor(max_workers=jobs,
                                   mp_context=multiprocessing.get_context("spawn"))
    return RayExecutor(address=address, num_cpus=jobs)


def engine_width(executor: Executor, jobs: int) -> int:
    """How many tasks the engine runs at once (the Ray cluster's CPUs, else ``jobs``)."""
    if isinstance(executor, RayExecutor):
        return executor.cpus
    return jobs
