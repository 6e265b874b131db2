"""The compiled kernels' disk cache: one compiled copy per version of the sources."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from drake_qmpc.core import jit

pytestmark = pytest.mark.skipif(not jit.COMPILED, reason="numba is not installed")

PACKAGE = Path(jit.__file__).resolve().parents[1]

# A small kernel's first call, and whether numba loaded it from the disk cache.
PROBE = """
import numpy as np
from drake_qmpc.core import motion
out = np.zeros(16)
motion._liftoff_into(np.zeros(16), np.ones(4), np.arange(12.0), out)
assert out[4:].tolist() == list(range(12))
kernel = motion._liftoff_into
print("hits", sum(kernel.stats.cache_hits.values()),
      "misses", sum(kernel.stats.cache_misses.values()))
"""


def _probe(root: Path, cache: Path) -> str:
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_CACHE_DIR": str(cache)}
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, cwd=root, text=True,
                         capture_output=True, check=True).stdout
    return out.strip().splitlines()[-1]


def test_two_checkouts_of_the_same_sources_share_their_compiled_kernels(tmp_path):
    # The first checkout compiles (a miss), a second at another path loads what the first
    # wrote: the cache is keyed on the sources, not on where they are.
    for name in ("a", "b"):
        shutil.copytree(PACKAGE, tmp_path / name / "drake_qmpc",
                        ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    assert _probe(tmp_path / "a", cache) == "hits 0 misses 1"
    assert _probe(tmp_path / "b", cache) == "hits 1 misses 0"
    # An edit under core/ is a new version: compiled afresh, beside the first.
    source = tmp_path / "b" / "drake_qmpc" / "core" / "so3.py"
    source.write_text(source.read_text() + "\n# an edit\n")
    assert _probe(tmp_path / "b", cache) == "hits 0 misses 1"
    assert len(list((cache / "drake_qmpc").iterdir())) == 2
