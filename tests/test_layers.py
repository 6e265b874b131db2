"""The package's layers, held by one test over every module's imports (scripts/structure.py
reads them): no import circle, no arrow running back up the layers, the core free of Drake's
systems framework, and no system module importing another."""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def structure():
    spec = importlib.util.spec_from_file_location("structure", ROOT / "scripts/structure.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["structure"] = module
    spec.loader.exec_module(module)
    return module.read_structure(ROOT / "drake_qmpc")


def test_no_import_circle(structure):
    assert structure.circles() == []


def test_no_arrow_runs_back_up_the_layers(structure):
    assert structure.upward() == []


def test_the_core_is_numpy_not_the_systems_framework(structure):
    """core/ imports only core/ (and the exceptions), never pydrake.systems; only the QP
    backends use pydrake.solvers (Drake's MathematicalProgram)."""
    for module, imported in structure.external.items():
        if not module.startswith("core."):
            continue
        for name in imported:
            assert not name.startswith("pydrake.systems"), f"{module} imports {name}"
            if name.startswith("pydrake.solvers"):
                assert module == "core.qp_backends", f"{module} imports {name}"
    for importer, imported, line, _ in structure.edges:
        if importer.startswith("core."):
            assert imported.startswith("core.") or imported == "errors", \
                f"{importer}:{line} imports {imported}"


def _defines_leaf_system(path: Path) -> bool:
    text = path.read_text(encoding="utf-8")
    return "(LeafSystem)" in text or "(LeafSystem," in text


def test_no_system_imports_another_system(structure):
    """A module under systems/ that defines a LeafSystem imports no other module that does;
    what systems share lives in core/ or in a module of systems/ without a system."""
    systems = {m for m in structure.layer if m.startswith("systems.")
               and _defines_leaf_system(ROOT / "drake_qmpc" / (m.replace(".", "/") + ".py"))}
    assert {"systems.mpc", "systems.torque"} <= systems  # the test sees them
    for importer, imported, line, _ in structure.edges:
        if importer in systems:
            assert imported not in systems, f"{importer}:{line} imports {imported}"
            assert imported.startswith(("core.", "systems.")) or imported == "errors", \
                f"{importer}:{line} imports {imported}"


def test_a_circle_and_an_upward_arrow_are_seen(tmp_path, structure):
    """The checks above can fail: a package whose core imports its systems is caught."""
    package = tmp_path / "pkg"
    (package / "core").mkdir(parents=True)
    (package / "systems").mkdir()
    for path in ("__init__.py", "core/__init__.py", "systems/__init__.py"):
        (package / path).write_text("")
    (package / "core/a.py").write_text("from pkg.systems import b\n")
    (package / "systems/b.py").write_text("def f():\n    from pkg.core import a\n")
    s = sys.modules["structure"].read_structure(package)
    assert s.circles() == [["core.a", "systems.b"]]
    assert s.upward() == [("core.a", "systems.b")]
    assert s.local_imports == [("systems.b", 2)]


def test_the_drawing_and_its_figures(tmp_path, capsys, structure):
    assert sys.modules["structure"].main(["--out", str(tmp_path / "structure")]) == 0
    out = capsys.readouterr().out
    assert "circles: 0" in out and "upward_arrows: 0" in out
    dot = (tmp_path / "structure.dot").read_text()
    assert dot.startswith("digraph") and "L4 -> L1 [" in dot  # systems import core
    assert "mpc, " in dot and "color=red" not in dot
