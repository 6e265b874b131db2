"""TruthEstimator: the estimated robot state of Fig. 2, from the plant state.

A thin system over :mod:`drake_qmpc.core.estimation`: like the paper's estimator (motion
capture fused with an IMU, Sec. IV-A) it reports the base pose and twist, the joint
states and the feet's contact points, and low-pass filters the estimated velocities.
Optional Gaussian noise and constant biases (seeded, off by default) stand in for sensor
error. Its ports are the estimator contract's (:mod:`drake_qmpc.systems.estimators`).
"""


import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_qmpc.core.estimation import (
    EstimatorConfig,
    TruthEstimatorNoise,
    low_pass_gain,
    perturbed_measurement,
    truth_tick,
)
from drake_qmpc.core.jit import writable
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.systems.estimators import EstimatorOutputs


class TruthEstimator(EstimatorOutputs, LeafSystem):
    """Estimates the base and joint state (and the feet's contact points) at 500 Hz.

    .. pydrake_system::

        name: TruthEstimator
        input_ports:
        - plant_state
        output_ports:
        - estimated_state
        - foot_positions
        - body_state
        - contact_estimate

    ``plant_state`` is the true state in the canonical layout of the robot's ``model``
    (``model.state_layout``: legs FL, FR, RL, RR), as the diagram's permutation of the
    plant's state gives it. ``estimated_state`` has the same layout x = [quat_WB (wxyz),
    p_WB, q_joints, w_WB_W, v_WB_W, qdot_joints] (37,). ``foot_positions`` (12,) stacks the four feet's
    contact points p_WF in world (leg order FL, FR, RL, RR). ``body_state`` (12,) is
    [p_WB, roll-pitch-yaw, v_WB_W, w_WB_W] for logs and plots. ``contact_estimate`` (4, FL
    FR RL RR; 0/1) flags the feet whose estimated contact point is within
    ``CONTACT_HEIGHT`` of the ground (``ground_height(x, y)`` of arrays: flat by default).

    This is ``estimator.kind: truth``.
    """

    #: Height of a foot's contact point above the ground under which it is in contact [m].
    CONTACT_HEIGHT = 0.005

    def __init__(self, model: QuadrupedModel, config: EstimatorConfig | None = None,
                 noise: TruthEstimatorNoise | None = None, ground_height=None):
        super().__init__()
        self._ground = ground_height
        geometry, layout = model.geometry, model.state_layout
        self._cfg = config or EstimatorConfig()
        self._cfg.validate()
        self._noise = noise or TruthEstimatorNoise()
        self._noise.validate()
        self._noisy = self._noise.active
        self._geom = geometry
        self._layout = layout
        self._alpha = low_pass_gain(self._cfg.velocity_cutoff_hz, self._cfg.period)
        self._plant_state_port = self.DeclareVectorInputPort("plant_state", layout.size)
        # Until the initialization event reads the plant, hold a valid (identity) pose.
        # The feet's contact points are computed with the estimate (every consumer needs
        # them every tick) and output straight from the state, like the estimate itself.
        self._state_index, self._feet_index = self.DeclareEstimateState(model)
        self._contact_index = self.DeclareDiscreteState(np.ones(4))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._cfg.period, offset_sec=0.0, update=self._Update)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        self.DeclareEstimatorOutputs(layout, self._state_index, self._feet_index,
                                     contact_state=self._contact_index)

    # -- events ----------------------------------------------------------------------
    def _Initialize(self, context, discrete_state):
        x = self._Measure(context, step=0)
        self._Store(discrete_state, x, x)

    def _Update(self, context, discrete_state):
        step = round(context.get_time() / self._cfg.period)
        self._Store(discrete_state, context.get_discrete_state(self._state_index).get_value(),
                    self._Measure(context, step))

    def _Store(self, discrete_state, previous: np.ndarray, measured: np.ndarray) -> None:
        """The filtered estimate of ``previous`` and ``measured``, the feet's contact
        points and the contact estimate, into the state: one compiled call
        (:func:`~drake_qmpc.core.estimation.truth_tick`)."""
        L = self._layout
        x = discrete_state.get_mutable_vector(self._state_index).get_mutable_value()
        feet = discrete_state.get_mutable_vector(self._feet_index).get_mutable_value()
        contact = discrete_state.get_mutable_vector(self._contact_index).get_mutable_value()
        truth_tick(writable(previous), measured, self._alpha, L.w.start, L.quat.start,
                   L.p.start, L.q.start, self._geom._fk_array, self._geom.foot_radius,
                   self.CONTACT_HEIGHT, x, feet, contact)
        if self._ground is not None:  # the contact height above the ground under the foot
            z = feet[2::3] - self._ground(feet[0::3], feet[1::3])
            contact[:] = (z < self.CONTACT_HEIGHT).astype(float)

    def _Measure(self, context, step: int) -> np.ndarray:
        x = np.array(self._plant_state_port.Eval(context), dtype=float)
        return perturbed_measurement(x, self._noise, step, self._layout) if self._noisy else x
