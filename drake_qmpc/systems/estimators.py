"""The estimator port contract: what every state estimator of Fig. 2 reads and outputs.

Three estimators implement it, one per value of ``estimator.kind``
(:data:`~drake_qmpc.core.estimation.ESTIMATOR_KINDS`):

- ``truth``: :class:`drake_qmpc.systems.truth.TruthEstimator`, the plant's state (plus the
  scenario's optional ``sensor_noise``);
- ``mocap_imu``: :class:`drake_qmpc.systems.mocap_imu.MocapImuEstimator`, motion capture
  fused with the IMU (the paper's experiments, Sec. IV-A);
- ``kinematic_inertial``:
  :class:`drake_qmpc.systems.kinematic_inertial.KinematicInertialEstimator`, the onboard
  sensors only (IMU, encoders, joint torques).

The diagram builds the one of ``estimator.kind`` (``drake_qmpc.diagram.MakeEstimator``) and
the reference, MPC and torque systems read its outputs whichever it is.

**Inputs.** An estimator declares the inputs it needs; the diagram wires each by its name:

- a sensor output (``drake_qmpc.systems.sensors.SENSOR_PORTS``): ``accel`` (3, specific
  force in the IMU frame [m/s^2]), ``gyro`` (3, [rad/s]), ``joint_q``, ``joint_v``,
  ``joint_tau`` (12 each, encoder angles [rad], rates [rad/s], measured torques [N m],
  canonical joint order), ``mocap_pose`` (7: x, y, z [m], qw, qx, qy, qz) and
  ``mocap_valid`` (1: 0 or 1), from the :class:`~drake_qmpc.systems.sensors.Sensors`
  block (only the sensors some estimator reads are built);
- ``plant_state``: the true state in the canonical layout (``model.state_layout``), through
  the ``latency.sensing`` delay line if there is one;
- ``leg_reference``: the reference generator's
  (:data:`~drake_qmpc.core.layout.LEG_REFERENCE`), whose stance flags are the gait
  schedule.

An input of any other name is a configuration error of the diagram.

**Outputs.** Every estimator declares these four (:class:`EstimatorOutputs` declares them):

- ``estimated_state`` (37,): the layout of the plant state (``model.state_layout``),
  x = [quat_WB (wxyz), p_WB [m], q_joints [rad], w_WB_W [rad/s], v_WB_W [m/s],
  qdot_joints [rad/s]], legs FL, FR, RL, RR;
- ``foot_positions`` (12,): the feet's contact points p_WF in world [m] from the
  estimate (:data:`~drake_qmpc.core.layout.FOOT_POSITIONS`, leg by leg);
- ``body_state`` (12,): [p_WB, roll-pitch-yaw, v_WB_W, w_WB_W] of the estimate
  (:data:`~drake_qmpc.core.layout.BODY_STATE`), for logs and plots;
- ``contact_estimate`` (4,): per foot FL, FR, RL, RR, the probability (or 0/1) that it is
  in contact (:data:`~drake_qmpc.core.layout.CONTACT_ESTIMATE`).

The estimate and the contact points are discrete state, output as they are (every
consumer reads them at every tick); the body state is computed from the estimate when read.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from pydrake.systems.framework import BasicVector

from drake_qmpc.core.estimation import contact_points_world
from drake_qmpc.core.layout import BODY_STATE, CONTACT_ESTIMATE, VectorLayout
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.so3 import quat_wxyz_to_rotation, rotation_to_rpy


class EstimatorOutputs:
    """The estimator contract's state and outputs, mixed into an estimator's LeafSystem
    (``class MyEstimator(EstimatorOutputs, LeafSystem)``).

    :meth:`DeclareEstimateState` declares the estimate and the feet's contact points as
    discrete state; :meth:`DeclareEstimatorOutputs` declares the four outputs of the
    contract (the module's docstring) from them.
    """

    def DeclareEstimateState(self, model: QuadrupedModel) -> tuple[object, object]:
        """Declare the estimate and the feet's contact points as two discrete state groups,
        at the identity pose at the origin (a valid state until the initialization event
        writes the first estimate).

        Returns:
            The (estimate, contact points) discrete state indices.
        """
        layout = model.state_layout
        x_default = np.zeros(layout.size)
        x_default[layout.quat.start] = 1.0
        estimate = self.DeclareDiscreteState(x_default)
        feet = self.DeclareDiscreteState(
            contact_points_world(x_default, model.geometry, layout).reshape(-1))
        return estimate, feet

    def DeclareEstimatorOutputs(self, layout: VectorLayout, estimate, feet, *,
                                contact_state=None, contact_calc: Callable | None = None,
                                contact_prerequisites=None) -> None:
        """Declare ``estimated_state``, ``foot_positions``, ``body_state`` and
        ``contact_estimate``.

        Args:
            layout: the estimate's layout (``model.state_layout``).
            estimate, feet: the discrete state indices of the estimate and of the feet's
                contact points (:meth:`DeclareEstimateState`).
            contact_state: the discrete state index of the contact estimate (4,); or
            contact_calc: ``(context, output)`` computing it, depending on
                ``contact_prerequisites`` (a set of tickets).
        """
        if (contact_state is None) == (contact_calc is None):
            raise ValueError("give one of contact_state and contact_calc")
        self._estimate_layout = layout
        self._estimate_index = estimate
        self.DeclareStateOutputPort("estimated_state", estimate)
        self.DeclareStateOutputPort("foot_positions", feet)
        self.DeclareVectorOutputPort(
            "body_state", BODY_STATE.size, self._CalcBodyState,
            prerequisites_of_calc={self.discrete_state_ticket(estimate)})
        if contact_state is not None:
            self.DeclareStateOutputPort("contact_estimate", contact_state)
        else:
            self.DeclareVectorOutputPort("contact_estimate", CONTACT_ESTIMATE.size,
                                         contact_calc,
                                         prerequisites_of_calc=contact_prerequisites)

    def _CalcBodyState(self, context, output: BasicVector) -> None:
        s = self._estimate_layout.unpack(
            context.get_discrete_state(self._estimate_index).get_value())
        rpy = rotation_to_rpy(quat_wxyz_to_rotation(s["quat"]))
        output.SetFromVector(np.concatenate([s["p"], rpy, s["v"], s["w"]]))
