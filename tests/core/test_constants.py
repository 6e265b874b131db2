"""The world's constants (core/constants.py) are the plant's."""

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_qmpc.core.constants import GRAVITY, GRAVITY_W


def test_gravity_is_the_plants_default_gravity():
    g = MultibodyPlant(0.001).gravity_field().gravity_vector()
    np.testing.assert_array_equal(g, GRAVITY_W)  # bit for bit: the MPC's model is the plant's
    assert GRAVITY_W == (0.0, 0.0, -GRAVITY)

