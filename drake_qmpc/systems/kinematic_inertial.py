"""KinematicInertialEstimator: the base state from the robot's own sensors (Fig. 2).

A thin system over :class:`drake_qmpc.core.kinematic_inertial.KinematicInertialFilter`:
the IMU's attitude filter, the contacts from the joint torques and the gait schedule, and
the Kalman filter of the base position and velocity with the legs' kinematics as
measurements, at 500 Hz, with the filter's state in the Context. Its ports are the
estimator contract's (:mod:`drake_qmpc.systems.estimators`).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.kinematic_inertial import FILTER_STATE, KinematicInertialFilter
from drake_qmpc.core.kinematic_inertial_config import KinematicInertialConfig
from drake_qmpc.core.layout import LEG_REFERENCE
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.systems.estimators import EstimatorOutputs


class KinematicInertialEstimator(EstimatorOutputs, LeafSystem):
    """Estimates the base and joint state from the IMU, the encoders and the joint torques.

    .. pydrake_system::

        name: KinematicInertialEstimator
        input_ports:
        - accel
        - gyro
        - joint_q
        - joint_v
        - joint_tau
        - leg_reference
        - plant_state
        output_ports:
        - estimated_state
        - foot_positions
        - body_state
        - contact_estimate

    Inputs: ``accel`` (3, specific force in the IMU frame [m/s^2]: the IMU at
    ``imu_rotation``, ``imu_position`` on the base, by default the base frame), ``gyro``
    (3 [rad/s]), ``joint_q``, ``joint_v``, ``joint_tau`` (the encoders' angles and rates
    and the measured torques, canonical joint order); ``leg_reference`` (the
    reference generator's, :data:`~drake_qmpc.core.layout.LEG_REFERENCE`): its stance flags
    are the gait schedule, the contact detector's prior; ``plant_state`` (the true state,
    the state layout), read once, at initialization and never after: the initial pose
    defines the world frame (position and yaw), as for a robot switched on at a known
    place.

    Outputs as :class:`~drake_qmpc.systems.truth.TruthEstimator`'s:
    ``estimated_state`` (the state layout), ``foot_positions`` (12, the feet's contact
    points in world from the estimate), ``body_state`` (12, [p, rpy, v, w]); and
    ``contact_estimate`` (4, the fused contact probabilities, legs FL, FR, RL, RR).
    """

    def __init__(self, model: QuadrupedModel, config: KinematicInertialConfig | None = None,
                 *, period: float = 0.002, velocity_cutoff_hz: float = 60.0,
                 imu_rotation=None, imu_position=None):
        super().__init__()
        layout = model.state_layout
        n = layout.q.stop - layout.q.start
        self._geom, self._layout = model.geometry, layout
        self._filter = KinematicInertialFilter(
            config or KinematicInertialConfig(), model.geometry, period,
            inertia=model.leg_inertia, layout=layout, velocity_cutoff_hz=velocity_cutoff_hz,
            imu_rotation=imu_rotation, imu_position=imu_position)
        self._filter.warm_up()  # the compiled kernel, loaded while the diagram is built
        self._ports = {name: self.DeclareVectorInputPort(name, size) for name, size in (
            ("accel", 3), ("gyro", 3), ("joint_q", n), ("joint_v", n), ("joint_tau", n),
            ("leg_reference", LEG_REFERENCE.size), ("plant_state", layout.size))}
        self._stance = LEG_REFERENCE.stance
        x_default = np.zeros(layout.size)
        x_default[layout.quat.start] = 1.0
        self._filter_index = self.DeclareDiscreteState(self._filter.initial_state(x_default))
        self._state_index, self._feet_index = self.DeclareEstimateState(model)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period, offset_sec=0.0, update=self._Update)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        self.DeclareEstimatorOutputs(
            layout, self._state_index, self._feet_index, contact_calc=self._CalcContact,
            contact_prerequisites={self.discrete_state_ticket(self._filter_index)})

    @property
    def filter(self) -> KinematicInertialFilter:
        """The numpy filter this system steps."""
        return self._filter

    # -- events ----------------------------------------------------------------------
    def _Initialize(self, context, discrete_state):
        x0 = np.array(self._ports["plant_state"].Eval(context), dtype=float)
        self._Store(discrete_state, self._filter.initial_state(x0), x0[self._layout.q])

    def _Update(self, context, discrete_state):
        p = self._ports
        est = discrete_state.get_mutable_vector(self._state_index).get_mutable_value()
        feet = discrete_state.get_mutable_vector(self._feet_index).get_mutable_value()
        s = self._filter.step_arrays(
            context.get_discrete_state(self._filter_index).get_value(),
            p["accel"].Eval(context), p["gyro"].Eval(context), p["joint_q"].Eval(context),
            p["joint_v"].Eval(context), p["joint_tau"].Eval(context),
            p["leg_reference"].Eval(context)[self._stance], context.get_time(), est, feet)
        discrete_state.get_mutable_vector(self._filter_index).SetFromVector(s)

    def _Store(self, discrete_state, s: np.ndarray, joint_q) -> None:
        discrete_state.get_mutable_vector(self._filter_index).SetFromVector(s)
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(
            self._filter.estimate(s, joint_q))
        discrete_state.get_mutable_vector(self._feet_index).SetFromVector(
            self._filter.contact_points(s, joint_q))

    # -- outputs ---------------------------------------------------------------------
    def _CalcContact(self, context, output: BasicVector):
        output.SetFromVector(
            context.get_discrete_state(self._filter_index).get_value()[FILTER_STATE.probability])

