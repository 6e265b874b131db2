"""MocapImuEstimator: the paper's experimental estimator (motion capture fused with the IMU,
low-pass filtered velocities), over :mod:`drake_qmpc.core.mocap_imu`.

``estimator.kind: mocap_imu``. It reads only sensors (:mod:`drake_qmpc.systems.sensors`)
and outputs what every estimator outputs (the contract of
:mod:`drake_qmpc.systems.estimators`), so the reference, MPC and torque systems do not
change.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.estimation import EstimatorConfig, contact_points_world, low_pass_gain
from drake_qmpc.core.layout import LEG_REFERENCE, state_block_starts
from drake_qmpc.core.mocap_imu import (
    FUSION_SIZE,
    estimator_step,
    fusion_initial,
    fusion_params,
)
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.systems.estimators import EstimatorOutputs


class MocapImuEstimator(EstimatorOutputs, LeafSystem):
    """Motion capture + IMU fusion at the estimator's rate (500 Hz).

    .. pydrake_system::

        name: MocapImuEstimator
        input_ports:
        - accel
        - gyro
        - joint_q
        - joint_v
        - mocap_pose
        - mocap_valid
        - leg_reference
        output_ports:
        - estimated_state
        - foot_positions
        - body_state
        - contact_estimate

    ``estimated_state`` has the layout ``model.state_layout``; the joints are the encoders'
    (angles as read, rates low-pass filtered), the base pose the fused one, its velocities
    low-pass filtered (``estimator.velocity_cutoff_hz``). ``contact_estimate`` (4, FL FR RL
    RR) is the gait schedule's stance (the ``leg_reference``'s flags), as in the paper's
    experiments.

    Args:
        model: the robot. config: ``estimator`` (its ``mocap_imu`` gains).
        gravity_z: g along world z [m/s^2]; capture_period, latency: the motion capture's
            period and latency [s] (the latency is compensated if the config says so).
        imu_rotation, imu_position: the IMU's pose on the base, R_BS and p_BS [m] (None:
            the base frame).
    """

    def __init__(self, model: QuadrupedModel, config: EstimatorConfig, *, gravity_z: float,
                 capture_period: float, latency: float, imu_rotation=None, imu_position=None):
        super().__init__()
        self._cfg = config
        self._fcfg = config.mocap_imu
        self._geom, self._layout = model.geometry, model.state_layout
        L = self._layout
        n = L.q.stop - L.q.start
        self._dt = config.period
        self._gz = float(gravity_z)
        self._Tm = float(capture_period)
        self._latency = float(latency) if self._fcfg.compensate_latency else 0.0
        self._alpha = low_pass_gain(config.velocity_cutoff_hz, config.period)
        self._prm = fusion_params(dt=self._dt, gravity_z=self._gz, capture_period=self._Tm,
                                  latency=self._latency, cfg=self._fcfg,
                                  imu_rotation=imu_rotation, imu_position=imu_position)
        self._lay = state_block_starts(self._layout)
        self._fk = np.array(self._geom._fk, dtype=float)
        # Load (the first time: compile) the kernel while the diagram is built.
        f0, x0 = np.array(fusion_initial(np.zeros(3), (1, 0, 0, 0))), np.zeros(L.size)
        estimator_step(f0, np.zeros(3), np.zeros(3), f0[16:23], True, np.zeros(n), np.zeros(n),
                       x0, self._prm, self._alpha, self._lay, self._fk,
                       self._geom.foot_radius, x0.copy(), np.zeros(12))
        self._ports = {name: self.DeclareVectorInputPort(name, size) for name, size in (
            ("accel", 3), ("gyro", 3), ("joint_q", n), ("joint_v", n), ("mocap_pose", 7),
            ("mocap_valid", 1), ("leg_reference", LEG_REFERENCE.size))}
        self._fusion = self.DeclareDiscreteState(np.array(fusion_initial(np.zeros(3),
                                                                         (1, 0, 0, 0))))
        self._est, self._feet = self.DeclareEstimateState(model)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._Update)
        # the schedule's stance now: a function of the input, computed when read (logged)
        self.DeclareEstimatorOutputs(
            L, self._est, self._feet, contact_calc=self._CalcContact,
            contact_prerequisites={self._ports["leg_reference"].ticket()})
        assert FUSION_SIZE == len(fusion_initial(np.zeros(3), (1, 0, 0, 0)))

    def _Initialize(self, context, discrete_state):
        P, L = self._ports, self._layout
        pose = P["mocap_pose"].Eval(context)
        f = np.array(fusion_initial(pose[:3], pose[3:]))
        discrete_state.get_mutable_vector(self._fusion).SetFromVector(f)
        x = np.zeros(L.size)  # at rest
        x[L.quat], x[L.p] = f[0:4], f[7:10]
        x[L.q], x[L.qd] = P["joint_q"].Eval(context), P["joint_v"].Eval(context)
        discrete_state.get_mutable_vector(self._est).SetFromVector(x)
        discrete_state.get_mutable_vector(self._feet).SetFromVector(
            contact_points_world(x, self._geom, L).reshape(-1))

    def _Update(self, context, discrete_state):
        P = self._ports
        est = discrete_state.get_mutable_vector(self._est).get_mutable_value()
        feet = discrete_state.get_mutable_vector(self._feet).get_mutable_value()
        # (the fused state's buffer holds the current one; the kernel writes the next)
        fused = discrete_state.get_mutable_vector(self._fusion).get_mutable_value()
        estimator_step(
            fused, P["accel"].Eval(context),
            P["gyro"].Eval(context), P["mocap_pose"].Eval(context),
            P["mocap_valid"].Eval(context)[0] > 0.5, P["joint_q"].Eval(context),
            P["joint_v"].Eval(context), context.get_discrete_state(self._est).get_value(),
            self._prm, self._alpha, self._lay, self._fk, self._geom.foot_radius, est, feet,
            fused)

    def _CalcContact(self, context, output: BasicVector):
        output.SetFromVector(self._ports["leg_reference"].Eval(context)[LEG_REFERENCE.stance])
