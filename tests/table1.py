"""The paper's robot (``models/table1.yaml``, ``models/quadruped.urdf``) as the tests build it."""

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.core.leg_kinematics import DEFAULT_GEOMETRY, LEG_NAMES
from drake_qmpc.robots.environment import PlantConfig
from drake_qmpc.robots.loading import AddedQuadruped, AddQuadruped

#: The bodies carrying the foot spheres (the URDF has no foot body), in leg order.
CALF_BODIES: tuple[str, ...] = tuple(f"{leg}_calf" for leg in LEG_NAMES)
#: The foot-sphere center F in its calf frame C [m], (3,).
P_CF_C = np.array([0.0, 0.0, -DEFAULT_GEOMETRY.l_calf])


def AddTable1(builder: DiagramBuilder | None = None, config: PlantConfig | None = None
              ) -> AddedQuadruped:
    """Adds the paper's robot on flat ground to ``builder`` (a new one if None)."""
    return AddQuadruped(builder or DiagramBuilder(), "table1", config)
