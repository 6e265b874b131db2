"""The paper's robot (``models/table1.yaml``, ``models/quadruped.urdf``) as the tests build it."""

from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.core.leg_kinematics import DEFAULT_GEOMETRY, LEG_NAMES
from drake_qmpc.robots.environment import PlantConfig
from drake_qmpc.robots.loading import AddedQuadruped, AddQuadruped

#: The repository's models/ (the YAMLs and the URDF of this tree, whatever the package's
#: models_dir() points to).
MODELS = Path(__file__).resolve().parents[1] / "models"
#: The bodies carrying the foot spheres (the URDF has no foot body), in leg order.
CALF_BODIES: tuple[str, ...] = tuple(f"{leg}_calf" for leg in LEG_NAMES)
#: The foot-sphere center F in its calf frame C [m], (3,).
P_CF_C = np.array([0.0, 0.0, -DEFAULT_GEOMETRY.l_calf])


def AddTable1(builder: DiagramBuilder | None = None, config: PlantConfig | None = None
              ) -> AddedQuadruped:
    """Adds the paper's robot on flat ground to ``builder`` (a new one if None)."""
    return AddQuadruped(builder or DiagramBuilder(), "table1", config)


def Table1Copy(folder: Path, yaml=(), urdf=(), name: str = "mine") -> Path:
    """A copy of table1's YAML (named ``name``) and URDF in ``folder``, with the (old, new)
    text replacements ``yaml`` and ``urdf`` made (each must match): a robot made wrong on
    purpose. Returns the YAML's path."""
    texts = {"yaml": (MODELS / "table1.yaml").read_text(),
             "urdf": (MODELS / "quadruped.urdf").read_text()}
    for kind, edits in (("yaml", yaml), ("urdf", urdf)):
        for old, new in edits:
            assert old in texts[kind], old
            texts[kind] = texts[kind].replace(old, new)
    (folder / "quadruped.urdf").write_text(texts["urdf"])
    path = folder / f"{name}.yaml"
    path.write_text(texts["yaml"].replace("name: table1", f"name: {name}"))
    return path
