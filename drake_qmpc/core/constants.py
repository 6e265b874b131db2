"""Physical constants of the simulated world, named once.

The plant's gravity (Drake's default, ``MultibodyPlant.gravity_field()``) is
``GRAVITY_W``; the MPC's model, the foothold heuristic, the estimators and the metrics use
the same numbers. (The IMU's datasheet unit ``g_n = 9.80665 m/s^2`` is another thing:
:data:`drake_qmpc.core.sensors.STANDARD_GRAVITY`.)
"""

#: Magnitude of the gravitational acceleration [m/s^2].
GRAVITY: float = 9.81

#: The gravitational acceleration in the world frame, along -z [m/s^2].
GRAVITY_W: tuple[float, float, float] = (0.0, 0.0, -GRAVITY)
