"""pyproject.toml ships every package of the tree and every data file of models/ and
diagrams/ (a wheel holds what the list names, nothing else)."""

import tomllib
from fnmatch import fnmatch
from pathlib import Path

from drake_qmpc.robots.spec import models_dir
from drake_qmpc.scenario import scenarios_dir

ROOT = Path(__file__).resolve().parent.parent
SETUPTOOLS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_package_of_the_tree_is_listed():
    tree = {".".join(p.parent.relative_to(ROOT).parts)
            for p in (ROOT / "drake_qmpc").rglob("__init__.py")}
    listed = set(SETUPTOOLS["packages"])
    assert tree <= listed, f"not in pyproject.toml's packages: {sorted(tree - listed)}"
    data = {name for name in listed if name in SETUPTOOLS["package-dir"]}
    assert listed - data == tree, f"listed but not in the tree: {sorted(listed - data - tree)}"


def test_every_data_file_is_shipped():
    for package, folder in SETUPTOOLS["package-dir"].items():
        globs = SETUPTOOLS["package-data"][package]
        files = [p.name for p in (ROOT / folder).iterdir()
                 if p.is_file() and p.name != "__init__.py"]
        assert files
        unshipped = [f for f in files if not any(fnmatch(f, g) for g in globs)]
        assert not unshipped, f"{folder}/: not in package-data: {unshipped}"


def test_the_data_is_found_as_package_data():
    assert (models_dir() / "table1.yaml").is_file()
    assert (models_dir() / "quadruped.urdf").is_file()
    assert (scenarios_dir() / "stand.yaml").is_file()
