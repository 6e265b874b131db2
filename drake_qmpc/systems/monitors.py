"""FallMonitor: whether the robot has fallen, kept in the Context, and the run's stop;
FootForces: the contact forces the ground applies on each foot (the plant's contact
results), for the logs."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_qmpc.core.fall import (
    FALL_REASONS,
    FallCriteria,
    describe_fall,
    fall_reason,
    tilt_of_quaternion,
)
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.modes import LOCOMOTION

#: A leg joint this close to a position limit at a fall is named in its reason [rad].
JOINT_LIMIT_MARGIN = 0.02


class FallMonitor(LeafSystem):
    """Checks for a fall every ``period`` and, if asked, ends the simulation at one.

    Body contact is a geometry query of the current poses (SceneGraph's point-pair
    penetrations between the base's collision geometries and anything): no contact solve,
    and no reliance on the plant's contact results (not sampled each step).

    .. pydrake_system::

        name: FallMonitor
        input_ports:
        - plant_state
        - geometry_query
        - mode
        output_ports:
        - body_contact
        - fall

    ``mode`` (the controller's, as :class:`~drake_qmpc.systems.modes.ModeManager` gives it;
    may be left unconnected: locomotion): outside locomotion (damping, lying down, standing
    up, passive) the body may rest on the ground and sit low, so only a tilt past
    ``max_tilt`` (the robot rolled over) or a non-finite state is a fall.

    ``fall`` (2,) is [fell (0/1), time of the fall [s] (NaN before one)], the discrete
    state. A second discrete state keeps the reason: [code (an index into
    :data:`~drake_qmpc.core.fall.FALL_REASONS`), the value measured, the leg joint nearest
    its limit at the fall (-1: none within :data:`JOINT_LIMIT_MARGIN`)], read by
    :meth:`GetFallReason`. Parameters (numeric, per Context): [nominal base height [m],
    min_height_frac, max_tilt [rad], stop_on_fall (0/1)].

    Args:
        plant: the finalized plant (its own state ordering on ``plant_state``).
        model: the robot: its base must not touch the ground; its nominal standing height.
        criteria: default thresholds; period: time between checks [s].
    """

    def __init__(self, plant: MultibodyPlant, model: QuadrupedModel, *,
                 criteria: FallCriteria | None = None, period: float = 0.01,
                 stop_on_fall: bool = True):
        base_body_name, nominal_height = model.base_body, model.nominal_base_height
        super().__init__()
        criteria = criteria or FallCriteria()
        criteria.validate()
        self._body = frozenset(plant.GetCollisionGeometriesForBody(
            plant.GetBodyByName(base_body_name)))
        nq = plant.num_positions()
        base = plant.GetBodyByName(base_body_name)
        q0 = base.floating_positions_start()
        self._quat = slice(q0, q0 + 4)
        self._z = q0 + 6
        self._state_port = self.DeclareVectorInputPort("plant_state",
                                                       nq + plant.num_velocities())
        self._query_port = self.DeclareAbstractInputPort("geometry_query",
                                                         AbstractValue.Make(QueryObject()))
        self._mode_port = self.DeclareVectorInputPort("mode", BasicVector([LOCOMOTION, 0, 0]))
        self._params = self.DeclareNumericParameter(BasicVector(
            [float(nominal_height), criteria.min_height_frac, criteria.max_tilt,
             float(stop_on_fall)]))
        self._fall = self.DeclareDiscreteState([0.0, math.nan])
        self._reason = self.DeclareDiscreteState([0.0, math.nan, -1.0])
        self._joint_names = model.joint_names
        self._q_leg = np.array([i for leg in model.legs for i in leg.q_index])
        self._q_lower, self._q_upper = np.array(model.q_lower), np.array(model.q_upper)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._Check)
        # Cached on the geometry query alone: the logger's evaluation at the end of a step
        # serves the check at the start of the next (the same poses).
        self._body_contact = self.DeclareVectorOutputPort(
            "body_contact", 1, self._CalcBodyContact,
            prerequisites_of_calc={self._query_port.ticket()})
        self.DeclareStateOutputPort("fall", self._fall)

    def SetCriteria(self, context, criteria: FallCriteria, *, stop_on_fall: bool) -> None:
        """Set the thresholds and whether a fall ends the run, in ``context`` (this
        system's)."""
        criteria.validate()
        params = context.get_mutable_numeric_parameter(self._params)
        params.SetAtIndex(1, criteria.min_height_frac)
        params.SetAtIndex(2, criteria.max_tilt)
        params.SetAtIndex(3, float(stop_on_fall))

    def GetFall(self, context) -> tuple[bool, float | None]:
        """(fell, fall time [s] or None) in ``context`` (this system's)."""
        fell, t_fall = context.get_discrete_state(self._fall).get_value()
        return bool(fell > 0.5), (float(t_fall) if fell > 0.5 else None)

    def GetFallReason(self, context) -> dict | None:
        """Why the robot fell, in ``context`` (this system's): ``{"reason": one of
        FALL_REASONS, "value": the value measured or None, "joint_at_limit": the leg joint
        nearest its position limit or None, "text": one line}``; None before a fall."""
        if not self.GetFall(context)[0]:
            return None
        code, value, joint = context.get_discrete_state(self._reason).get_value().tolist()
        height, min_frac, max_tilt, _ = \
            context.get_numeric_parameter(self._params).get_value().tolist()
        text = describe_fall(int(code), value, nominal_height=height,
                             criteria=FallCriteria(min_frac, max_tilt))
        name = self._joint_names[int(joint)] if joint >= 0 else None
        if name is not None:
            text += f"; {name} at its position limit"
        return {"reason": FALL_REASONS[int(code)],
                "value": float(value) if math.isfinite(value) else None,
                "joint_at_limit": name, "text": text}

    def _JointAtLimit(self, q) -> int:
        """The leg joint (0-11) nearest its position limit if within the margin, else -1."""
        q = q[self._q_leg]
        margin = np.minimum(q - self._q_lower, self._q_upper - q)
        i = int(np.argmin(margin))
        return i if margin[i] <= JOINT_LIMIT_MARGIN else -1

    def _BodyTouches(self, context) -> bool:
        body = self._body
        return any(pair.id_A in body or pair.id_B in body
                   for pair in self._query_port.Eval(context).ComputePointPairPenetration())

    def _CalcBodyContact(self, context, output: BasicVector):
        output.SetAtIndex(0, float(self._BodyTouches(context)))

    def _Check(self, context, discrete_state):
        if context.get_discrete_state(self._fall).GetAtIndex(0) > 0.5:
            return EventStatus.DidNothing()
        x = self._state_port.Eval(context)
        height, min_frac, max_tilt, stop = \
            context.get_numeric_parameter(self._params).get_value().tolist()
        criteria = FallCriteria(min_frac, max_tilt)
        code, value = fall_reason(float(x[self._z]), x[self._quat].tolist(), False,
                                  nominal_height=height, criteria=criteria)
        resting = self._mode_port.HasValue(context) and \
            self._mode_port.Eval(context)[0] != LOCOMOTION
        if resting and code == FALL_REASONS.index("height"):  # low, but rolled over?
            tilt = tilt_of_quaternion(*x[self._quat].tolist())
            code, value = (FALL_REASONS.index("tilt"), tilt) if tilt > max_tilt else \
                (0, math.nan)
        if code == 0 and not resting and self._body_contact.Eval(context)[0] > 0.5:
            code, value = FALL_REASONS.index("body_contact"), math.nan
        if code == 0:
            return EventStatus.DidNothing()
        t = context.get_time()
        discrete_state.get_mutable_vector(self._fall).SetFromVector([1.0, t])
        discrete_state.get_mutable_vector(self._reason).SetFromVector(
            [float(code), value, float(self._JointAtLimit(np.asarray(x)))])
        if stop > 0.5:
            return EventStatus.ReachedTermination(self, f"fell at t = {t:.3f} s")
        return EventStatus.Succeeded()


class FootForces(LeafSystem):
    """The measured contact force on each foot: the sum of the plant's contact forces on
    the foot's body, in world (what a foot force sensor would read, with the sign of the
    force the ground applies on the foot, so f_z > 0 in stance).

    Point contacts and hydroelastic contacts (``hydroelastic_with_fallback``) are both
    read; a contact between two feet counts on both with opposite signs.

    .. pydrake_system::

        name: FootForces
        input_ports:
        - contact_results
        output_ports:
        - foot_forces

    ``foot_forces`` (12,) is the layout ``CONTACT_FORCES`` (f_FL_x, f_FL_y, f_FL_z, ...),
    the legs in canonical order (FL, FR, RL, RR).

    Args:
        plant: the finalized plant.
        model: the robot: its legs' foot frames name the foot bodies.
    """

    def __init__(self, plant: MultibodyPlant, model: QuadrupedModel):
        super().__init__()
        bodies = [plant.GetFrameByName(frame).body() for frame in model.foot_frames]
        self._leg_of_body = {int(b.index()): i for i, b in enumerate(bodies)}
        self._leg_of_geometry = {g: i for i, b in enumerate(bodies)
                                 for g in plant.GetCollisionGeometriesForBody(b)}
        self._n_legs = len(bodies)
        self._results_port = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self.DeclareVectorOutputPort("foot_forces", 3 * self._n_legs, self._CalcFootForces)

    def _CalcFootForces(self, context, output: BasicVector):
        results = self._results_port.Eval(context)
        f = np.zeros((self._n_legs, 3))
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            # contact_force is the force on body B; body A gets its opposite.
            f_B = np.asarray(info.contact_force())
            leg = self._leg_of_body.get(int(info.bodyB_index()))
            if leg is not None:
                f[leg] += f_B
            leg = self._leg_of_body.get(int(info.bodyA_index()))
            if leg is not None:
                f[leg] -= f_B
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            # F_Ac_W acts on the body of geometry M; the body of N gets its opposite.
            f_M = np.asarray(info.F_Ac_W().translational())
            surface = info.contact_surface()
            leg = self._leg_of_geometry.get(surface.id_M())
            if leg is not None:
                f[leg] += f_M
            leg = self._leg_of_geometry.get(surface.id_N())
            if leg is not None:
                f[leg] -= f_M
        output.SetFromVector(f.reshape(-1))
