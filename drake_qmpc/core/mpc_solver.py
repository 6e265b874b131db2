"""The MPC's solver: predict, assemble the QP (30)-(31), solve it through Drake.

Solved by default with Drake's ``MathematicalProgram`` and ``OsqpSolver``: one program per
number of decision variables is built once and its coefficients are updated in place each
call; other backends (Drake's Clarabel, DAQP, ProxQP) sit behind the same interface in
:mod:`drake_qmpc.core.qp_backends`, chosen by ``MpcConfig.backend``. A failed, inaccurate
or non-finite solve never reaches the caller: it gets a flagged fallback plan instead
(the previous plan shifted by one step, or a static weight distribution over the stance
feet).
"""


import time

import numpy as np

from drake_qmpc.core.centroidal import (
    STATE_DIM,
    check_inertia,
    predicted_states_kernel,
    prediction_factors,
    prediction_matrices,
    valid_state_kernel,
)
from drake_qmpc.core.constants import GRAVITY_W
from drake_qmpc.core.friction import friction_pyramid, friction_violation, tangent_basis
from drake_qmpc.core.jit import writable
from drake_qmpc.core.kkt import max_violation_kernel, sparse_rows
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.core.mpc_qp import (
    MpcReference,
    MpcSolution,
    assemble_qp,
    constraint_rows,
    mit_rpy_reference,
    reference_kernel,
    stance_columns,
)
from drake_qmpc.core.qp_backends import make_backend


def static_forces(schedule, mass: float, f_min: float, f_max: float,
                  gravity=GRAVITY_W) -> np.ndarray:
    """Weight spread evenly over the stance feet at every step, (K, n_feet, 3) [N]."""
    schedule = np.asarray(schedule, dtype=bool)
    n_feet, K = schedule.shape
    forces = np.zeros((K, n_feet, 3))
    weight = -mass * float(gravity[2])
    for k in range(K):
        n = int(schedule[:, k].sum())
        if n:
            forces[k, schedule[:, k], 2] = np.clip(weight / n, f_min, f_max)
    return forces


def _frozen_schedule(schedule, n_feet: int, K: int) -> np.ndarray:
    """``schedule`` as a read-only (n_feet, K) bool array (a copy unless it is one already:
    the plan keeps it, so never the caller's writable array).

    Raises:
        ValueError: if its shape is not (n_feet, K).
    """
    schedule = np.asarray(schedule, dtype=bool)
    if schedule.flags.writeable:
        schedule = schedule.copy()
        schedule.setflags(write=False)
    if schedule.shape != (n_feet, K):
        raise ValueError(f"schedule must have shape ({n_feet}, {K}), got {schedule.shape}")
    return schedule


class CentroidalMpcSolver:
    """Builds and solves the MPC QP (30) each control step.

    A description, not a memory: the previous plan (warm start, fallback shift) is an
    argument of :meth:`solve` and the new plan its result, so the caller keeps the MPC's
    state (the ``CentroidalMpc`` system keeps it in its Context). What the object holds
    is fixed by the configuration, or a cache of pure functions of it (the constraint
    rows per contact count, the backend's programs per QP size).

    Usage::

        mpc = CentroidalMpcSolver(MpcConfig(variant="proposed"))
        sol = mpc.solve(p0, v0, R0, w0, feet, schedule, reference)
        sol = mpc.solve(p0, v0, R0, w0, feet, schedule, reference, previous=sol)
        f_now = sol.first_forces

    Args:
        config: the MPC's parameters.
        gravity: (3,) [m/s^2]; normal: (3,) contact normal of every foot.

    Raises:
        ValueError: a bad configuration field, or a backend that is not installed.
    """

    def __init__(self, config: MpcConfig, *, gravity=GRAVITY_W, normal=(0.0, 0.0, 1.0)):
        config.validate()
        self.config = config
        self.gravity = np.asarray(gravity, dtype=float)
        self.inertia_body = check_inertia(np.diag(np.asarray(config.inertia, dtype=float)))
        self.N_face, self.b_face = friction_pyramid(config.mu, normal, config.f_min,
                                                    config.f_max)
        self.normal = np.asarray(normal, dtype=float)
        n, o, t = tangent_basis(self.normal)
        self._basis = np.column_stack([o, t, n])  # world <- contact frame
        self._weights = config.state_weights()
        self._w_f = np.asarray(config.w_f, dtype=float)
        self.backend = make_backend(config.backend, config.qp)
        # Caches (pure functions of the configuration): constraint rows C, d and their
        # nonzeros per contact count; stance columns per schedule.
        self._rows: dict[int, tuple] = {}
        self._columns: dict[bytes, np.ndarray] = {}

    def initial_plan(self, n_feet: int = 4) -> MpcSolution:
        """The plan before the first solve: the weight spread over all feet, with status
        ``"initial"`` (not a fallback: nothing has been solved yet)."""
        K = self.config.horizon
        schedule = np.ones((n_feet, K), bool)
        cfg = self.config
        return MpcSolution(forces=static_forces(schedule, cfg.mass, cfg.f_min, cfg.f_max,
                                                self.gravity),
                           states=np.zeros((K, STATE_DIM)), status="initial", fallback=False,
                           solve_time_s=0.0, schedule=schedule)

    def warm_up(self, n_feet: int = 4) -> None:
        """Load (the first time: compile) the update's kernels now, not at the first
        update: two solves of a robot standing still (the second hot-started). The
        solver keeps nothing of them but its caches of pure functions."""
        K = self.config.horizon
        feet = np.zeros((n_feet, 3))
        feet[:, 0] = np.linspace(-0.2, 0.2, n_feet)
        feet[:, 1] = np.where(np.arange(n_feet) % 2 == 0, 0.15, -0.15)
        p0 = np.array([0.0, 0.0, 0.3])
        still = MpcReference(p=np.tile(p0, (K, 1)), v=np.zeros((K, 3)),
                             R=np.tile(np.eye(3), (K, 1, 1)), w=np.zeros((K, 3)))
        args = (p0, np.zeros(3), np.eye(3), np.zeros(3), feet, np.ones((n_feet, K), bool),
                still)
        self.solve(*args, previous=self.solve(*args))

    # ------------------------------------------------------------------------------
    def solve(self, p0, v0, R0, w0, feet, schedule, reference: MpcReference, *,
              previous: MpcSolution | None = None, inject_failure: bool = False
              ) -> MpcSolution:
        """One MPC update: predict, assemble, solve; never raises on a bad solve.

        Args:
            p0, v0: (3,) CoM position [m] and velocity [m/s] in world.
            R0: (3, 3) base orientation; w0: (3,) w_WB_W [rad/s].
            feet: (n_feet, 3) or (K, n_feet, 3) world contact points [m].
            schedule: (n_feet, K) bool, True where the foot is in stance at step k.
            reference: states x_1..x_K to track.
            previous: the plan of the previous update (its forces warm-start the QP and,
                shifted by one step, are the fallback), or None before the first solve.
            inject_failure: treat the solve as failed (fault injection in tests and
                robustness studies).

        Returns:
            The optimal plan, or a plan with ``fallback=True`` and the reason in ``status``.
        """
        cfg = self.config
        K = cfg.horizon
        t_start = time.perf_counter()
        if previous is not None and previous.status == "initial":
            previous = None  # the placeholder of initial_plan() is not a solved plan
        n_feet = np.asarray(feet).shape[-2]
        schedule = _frozen_schedule(schedule, n_feet, K)
        try:
            p0, v0, R0, w0, feet_k = self._checked_state(p0, v0, R0, w0, feet)
            x_ref = self.reference_vector(reference, R0)
        except ValueError as err:
            return self._fallback(previous, schedule, f"invalid_input: {err}", t_start, K,
                                  n_feet)
        if not schedule.any():
            return self._fallback(previous, schedule, "no_stance_foot", t_start, K, n_feet)
        R, b = prediction_factors(cfg.mass, self.inertia_body, p0, v0, R0, w0, cfg.dt, K,
                                  cfg.variant, self.gravity)
        t_predicted = time.perf_counter()
        key = schedule.tobytes()
        columns = self._columns.get(key)
        if columns is None:
            columns = self._columns[key] = stance_columns(schedule)
        C, d, rows = self._constraint_rows(len(columns) // 3)
        qp = assemble_qp(R, b, feet_k, p0, schedule, x_ref, self._weights, self._w_f, C, d,
                         columns, rows)
        t_built = time.perf_counter()
        guess = None
        if self.backend.warm_starts and previous is not None \
                and previous.forces.shape == (K, n_feet, 3):
            guess = previous.forces.reshape(-1)[columns]
        result = self.backend.solve(qp, guess)
        t_solved = time.perf_counter()
        x, status = result.x, result.status
        if inject_failure:
            x, status = None, "injected_failure"
        if x is None:
            return self._fallback(previous, schedule, status, t_start, K, n_feet, R, b,
                                  feet_k, p0)
        x = writable(x)
        viol = max_violation_kernel(*rows, d, x)  # NaN if x is not finite
        if not viol <= cfg.constraint_tolerance:
            return self._fallback(previous, schedule, f"{status}_violates_constraints",
                                  t_start, K, n_feet, R, b, feet_k, p0)
        f_full = np.zeros(3 * n_feet * K)
        f_full[columns] = x
        forces = f_full.reshape(K, n_feet, 3)
        if viol > 0.0:
            # Project tiny residuals onto the bounds so what leaves here satisfies (5).
            forces = self._project(forces, schedule)
        return MpcSolution(
            forces=forces, states=predicted_states_kernel(R, b, feet_k, p0, forces),
            status=status, fallback=False, solve_time_s=time.perf_counter() - t_start,
            iterations=result.iterations, n_vars=len(columns), schedule=schedule,
            build_time_s=t_built - t_start, qp_time_s=t_solved - t_built,
            n_constraints=len(d), prediction_time_s=t_predicted - t_start)

    def reference_vector(self, ref: MpcReference, R0: np.ndarray) -> np.ndarray:
        """Stack x_k^ref = [p, pdot, dtheta_ref = log(R_ref_k R0^T), omega] for k = 1..K
        (``mit``: [p, pdot, rpy_ref_k, omega], :func:`mit_rpy_reference`).

        Raises:
            ValueError: naming the field of ``ref`` of the wrong shape or not finite.
        """
        K = self.config.horizon
        # As they are: an MpcReference's arrays are read-only, one kernel signature.
        p, v = np.asarray(ref.p, dtype=float), np.asarray(ref.v, dtype=float)
        R, w = np.asarray(ref.R, dtype=float), np.asarray(ref.w, dtype=float)
        R0 = writable(R0)
        if p.shape == (K, 3) and v.shape == (K, 3) and R.shape == (K, 3, 3) \
                and w.shape == (K, 3):
            if self.config.variant != "mit":
                x_ref, ok = reference_kernel(p, v, R, w, R0)
                if ok:
                    return x_ref
            elif np.isfinite(p.sum() + v.sum() + R.sum() + w.sum()):
                x_ref = np.empty((K, 4, 3))
                x_ref[:, 0], x_ref[:, 1], x_ref[:, 3] = p, v, w
                x_ref[:, 2] = mit_rpy_reference(R, R0)
                return x_ref.reshape(-1)
        for name, arr, shape in (("p", p, (K, 3)), ("v", v, (K, 3)), ("R", R, (K, 3, 3)),
                                 ("w", w, (K, 3))):
            if arr.shape != shape:
                raise ValueError(f"reference.{name} must have shape {shape}, got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"reference.{name} contains non-finite values")
        raise AssertionError("unreachable")  # pragma: no cover

    # ------------------------------------------------------------------------------
    def _checked_state(self, p0, v0, R0, w0, feet):
        """The state as float arrays (feet as (K, n_feet, 3)); on anything wrong,
        prediction_matrices' ValueError."""
        p0, v0, R0, w0, feet = (writable(a) for a in (p0, v0, R0, w0, feet))
        K = self.config.horizon
        ok = (p0.shape == (3,) and v0.shape == (3,) and R0.shape == (3, 3)
              and w0.shape == (3,) and feet.shape[-1:] == (3,)
              and (feet.ndim == 2 or (feet.ndim == 3 and feet.shape[0] == K))
              and feet.shape[-2] >= 1)
        if ok:
            if feet.ndim == 2:
                feet = np.ascontiguousarray(np.broadcast_to(feet, (K,) + feet.shape))
            ok = valid_state_kernel(p0, v0, R0, w0, feet)
        if not ok:
            # The full checks, for the message that names the argument (never returns).
            cfg = self.config
            prediction_matrices(cfg.mass, self.inertia_body, p0, v0, R0, w0, feet, cfg.dt,
                                K, cfg.variant, self.gravity)
            raise ValueError("invalid state")  # pragma: no cover
        return p0, v0, R0, w0, feet

    def _constraint_rows(self, n_contacts: int):
        rows = self._rows.get(n_contacts)
        if rows is None:
            # Shared by every QP of this size: backends must not modify them (they stay
            # writable because DAQP's wrapper takes writable buffers only).
            C, d = constraint_rows(self.N_face, self.b_face, n_contacts)
            rows = self._rows[n_contacts] = (C, d, sparse_rows(C))
        return rows

    def _project(self, forces, schedule):
        """Clip residuals (at most ``constraint_tolerance``) so (5) holds exactly."""
        basis = self._basis
        local = forces @ basis  # (K, n_feet, 3) in (o, t, n)
        fn = np.clip(local[..., 2], self.config.f_min, self.config.f_max)
        lim = self.config.mu * fn
        local = np.stack([np.clip(local[..., 0], -lim, lim), np.clip(local[..., 1], -lim, lim),
                          fn], axis=-1)
        local[~schedule.T] = 0.0
        return local @ basis.T

    def _fallback(self, previous, schedule, status, t_start, K, n_feet, R=None, b=None,
                  feet_k=None, p0=None) -> MpcSolution:
        cfg = self.config
        forces = None
        static = static_forces(schedule, cfg.mass, cfg.f_min, cfg.f_max, self.gravity)
        if previous is not None and previous.forces.shape == (K, n_feet, 3):
            # The previous plan one step on; its last step filled with the static weight
            # distribution, so consecutive fallbacks end in it rather than in the plan's tail.
            # (Successive fallbacks keep shifting the same plan forward in time.)
            shifted = np.concatenate([previous.forces[1:], static[-1:]])
            viol = friction_violation(shifted, schedule.T, cfg.mu, self.normal, cfg.f_min,
                                      cfg.f_max)
            if viol <= 1e-9:
                forces = shifted
        if forces is None:
            forces = static
            status_src = "static"
        else:
            status_src = "shifted"
        if R is not None:
            states = predicted_states_kernel(R, b, feet_k, p0, writable(forces))
        else:
            states = np.zeros((K, STATE_DIM))
        return MpcSolution(forces=forces, states=states,
                           status=f"{status}; fallback={status_src}", fallback=True,
                           solve_time_s=time.perf_counter() - t_start, schedule=schedule)
