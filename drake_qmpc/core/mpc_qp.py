"""The MPC quadratic program (30)-(31): assembly in numpy, solved through Drake.

``minimize  sum_k ||e_k||^2_{W_k} + ||f||^2_{W_f}  subject to (5) for all i, k``

with ``e_k = x_k^ref - x_k`` (31) and ``x = A f + b`` from
:func:`drake_qmpc.core.centroidal.prediction_matrices`. As in the paper's
``C = 3 sum_k N_k``, only stance feet carry decision variables; the swing feet's forces
are exactly zero.

Solved with Drake's ``MathematicalProgram`` and ``OsqpSolver``: one program per number of
decision variables is built once and its coefficients are updated in place each call.
A failed, inaccurate or non-finite solve never reaches the caller: it gets a flagged
fallback plan instead (the previous plan shifted by one step, or a static weight
distribution over the stance feet).
"""


import time
from dataclasses import dataclass, field

import numpy as np

from drake_qmpc.core.centroidal import STATE_DIM, VARIANTS, prediction_matrices
from drake_qmpc.core.friction import friction_pyramid, friction_violation, tangent_basis
from drake_qmpc.core.so3 import log_so3

GRAVITY = (0.0, 0.0, -9.81)


@dataclass
class MpcConfig:
    """Parameters of the centroidal MPC (model of Table I, weights of (30), QP options)."""

    # Linearization: "proposed" (the paper) or "convex" (MIT convex MPC, ref. [36]).
    variant: str = "proposed"
    # Prediction horizon K [steps] and step Delta T [s]; 10 x 0.05 s = one 0.5 s gait cycle.
    horizon: int = 10
    dt: float = 0.05
    # Robot mass m [kg] (Table I: 12.4; the diagram sets the plant's total mass).
    mass: float = 12.4
    # Principal moments of inertia (I_x, I_y, I_z) of the base [kg m^2] (Table I).
    inertia: list[float] = field(default_factory=lambda: [0.067, 0.272, 0.324])
    # Friction coefficient mu of Eq. (5) (Table I).
    mu: float = 0.5
    # Normal-force bounds f^L, f^U of a stance foot [N].
    f_min: float = 1.0
    f_max: float = 160.0
    # Diagonal weights of the state error (31): position [1/m^2], velocity [s^2/m^2],
    # orientation dtheta [1/rad^2], angular velocity [s^2/rad^2].
    w_p: list[float] = field(default_factory=lambda: [40.0, 40.0, 100.0])
    w_pdot: list[float] = field(default_factory=lambda: [2.0, 2.0, 2.0])
    w_theta: list[float] = field(default_factory=lambda: [200.0, 200.0, 100.0])
    w_omega: list[float] = field(default_factory=lambda: [0.5, 0.5, 0.5])
    # Diagonal weight of the contact forces W_f [1/N^2].
    w_f: list[float] = field(default_factory=lambda: [1e-4, 1e-4, 1e-4])
    # OSQP options (names as OSQP's settings).
    osqp_eps_abs: float = 1e-4
    osqp_eps_rel: float = 1e-4
    osqp_max_iter: int = 4000
    osqp_polish: bool = False
    # A returned plan may violate (5) by at most this much [N] before it is rejected.
    constraint_tolerance: float = 0.5

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {self.variant!r}")
        if int(self.horizon) != self.horizon or self.horizon < 1:
            raise ValueError(f"horizon must be a positive integer, got {self.horizon}")
        for name in ("dt", "mass"):
            val = getattr(self, name)
            if not np.isfinite(val) or val <= 0:
                raise ValueError(f"{name} must be positive, got {val}")
        if len(self.inertia) != 3 or min(self.inertia) <= 0:
            raise ValueError(f"inertia must be 3 positive moments, got {self.inertia}")
        if not (self.mu >= 0 and np.isfinite(self.mu)):
            raise ValueError(f"mu must be nonnegative, got {self.mu}")
        if not (0.0 <= self.f_min <= self.f_max):
            raise ValueError(f"need 0 <= f_min <= f_max, got {self.f_min}, {self.f_max}")
        for name in ("w_p", "w_pdot", "w_theta", "w_omega", "w_f"):
            w = np.asarray(getattr(self, name), dtype=float)
            if w.shape != (3,) or not np.all(np.isfinite(w)) or np.any(w < 0):
                raise ValueError(f"{name} must be 3 nonnegative weights, got {list(w)}")
        if np.min(self.w_f) <= 0:
            raise ValueError("w_f must be positive (it makes the QP strictly convex)")

    def state_weights(self) -> np.ndarray:
        """(12,) diagonal of W_k, in the order of x_k = [p, pdot, dtheta, omega]."""
        return np.concatenate([self.w_p, self.w_pdot, self.w_theta, self.w_omega]).astype(float)


@dataclass
class MpcReference:
    """Reference states over the horizon, k = 1..K, world frame."""

    p: np.ndarray  # (K, 3) CoM positions [m]
    v: np.ndarray  # (K, 3) CoM velocities [m/s]
    R: np.ndarray  # (K, 3, 3) orientations R_WB
    w: np.ndarray  # (K, 3) angular velocities w_WB_W [rad/s]


@dataclass
class MpcSolution:
    """The MPC's answer: the whole force plan and what it predicts."""

    forces: np.ndarray  # (K, n_feet, 3) world contact forces [N], zero for swing feet
    states: np.ndarray  # (K, 12) predicted x_1..x_K = [p, pdot, dtheta, omega]
    status: str  # "solved", "solved_inaccurate", or why the fallback was used
    fallback: bool  # True when `forces` is a fallback plan, not an optimal one
    solve_time_s: float  # wall time of assembly + solve [s]
    iterations: int = 0
    n_vars: int = 0
    schedule: np.ndarray | None = None  # (n_feet, K) bool contact schedule it was solved for

    @property
    def first_forces(self) -> np.ndarray:
        """(n_feet, 3) forces to apply now, f_0."""
        return self.forces[0]


@dataclass
class QpData:
    """A condensed QP ``min 1/2 x^T H x + g^T x  s.t.  C x <= d`` over the stance forces."""

    H: np.ndarray  # (n, n)
    g: np.ndarray  # (n,)
    C: np.ndarray  # (m, n)
    d: np.ndarray  # (m,)
    columns: np.ndarray  # (n,) indices of the decision variables into the full f


def assemble_qp(A, b, x_ref, weights, w_f, schedule, N_face, b_face) -> QpData:
    """Cost and constraints of (30) in the stance forces only.

    Args:
        A, b: prediction X = A f + b, (12K, 3 n_feet K) and (12K,).
        x_ref: (12K,) stacked reference states.
        weights: (12,) diagonal of W_k (same for every k).
        w_f: (3,) diagonal of W_f per force.
        schedule: (n_feet, K) bool contact schedule (True = stance).
        N_face, b_face: (3, 6), (6,) of Eq. (5) for a stance foot.
    """
    schedule = np.asarray(schedule, dtype=bool)
    n_feet, K = schedule.shape
    stance = schedule.T.reshape(-1)  # (K n_feet,), k outer, i inner as in f
    columns = (np.flatnonzero(stance)[:, None] * 3 + np.arange(3)).reshape(-1)
    As = A[:, columns]
    Wd = np.tile(weights, K)
    WA = As * Wd[:, None]
    H = 2.0 * (As.T @ WA)
    H[np.diag_indices_from(H)] += 2.0 * np.tile(w_f, len(columns) // 3)
    g = 2.0 * (WA.T @ (b - x_ref))
    n_contacts = len(columns) // 3
    C = np.kron(np.eye(n_contacts), N_face.T)
    d = np.tile(b_face, n_contacts)
    return QpData(H=H, g=g, C=C, d=d, columns=columns)


def static_forces(schedule, mass: float, f_min: float, f_max: float,
                  gravity=GRAVITY) -> np.ndarray:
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


class _DrakeOsqpProgram:
    """A MathematicalProgram for a fixed number of variables, updated in place."""

    def __init__(self, n_vars: int, C: np.ndarray):
        from pydrake.solvers import MathematicalProgram

        self.prog = MathematicalProgram()
        self.x = self.prog.NewContinuousVariables(n_vars, "f")
        self.cost = self.prog.AddQuadraticCost(
            np.eye(n_vars), np.zeros(n_vars), self.x, is_convex=True
        )
        self.constraint = self.prog.AddLinearConstraint(
            C, np.full(C.shape[0], -np.inf), np.zeros(C.shape[0]), self.x
        )
        self.C = C.copy()


class CentroidalMpcSolver:
    """Builds and solves the MPC QP (30) each control step.

    Usage::

        mpc = CentroidalMpcSolver(MpcConfig(variant="proposed"))
        sol = mpc.solve(p0, v0, R0, w0, feet, schedule, reference)
        f_now = sol.first_forces

    Counts its solves and fallbacks (``n_solves``, ``n_fallbacks``).
    """

    def __init__(self, config: MpcConfig, *, gravity=GRAVITY, normal=(0.0, 0.0, 1.0)):
        from pydrake.solvers import OsqpSolver, SolverOptions

        config.validate()
        self.config = config
        self.gravity = np.asarray(gravity, dtype=float)
        self.inertia_body = np.diag(np.asarray(config.inertia, dtype=float))
        self.N_face, self.b_face = friction_pyramid(config.mu, normal, config.f_min,
                                                    config.f_max)
        self.normal = np.asarray(normal, dtype=float)
        self._weights = config.state_weights()
        self._w_f = np.asarray(config.w_f, dtype=float)
        self._solver = OsqpSolver()
        self._options = SolverOptions()
        sid = OsqpSolver.id()
        self._options.SetOption(sid, "eps_abs", float(config.osqp_eps_abs))
        self._options.SetOption(sid, "eps_rel", float(config.osqp_eps_rel))
        self._options.SetOption(sid, "max_iter", int(config.osqp_max_iter))
        self._options.SetOption(sid, "polishing", int(bool(config.osqp_polish)))
        self._options.SetOption(sid, "verbose", 0)
        self._programs: dict[int, _DrakeOsqpProgram] = {}
        self._previous: MpcSolution | None = None
        self.n_solves = 0
        self.n_fallbacks = 0
        # Test hook: when True the next solves are treated as failed (fault injection).
        self.inject_failure = False

    # ------------------------------------------------------------------------------
    def solve(self, p0, v0, R0, w0, feet, schedule, reference: MpcReference) -> MpcSolution:
        """One MPC update: predict, assemble, solve; never raises on a bad solve.

        Args:
            p0, v0: (3,) CoM position [m] and velocity [m/s] in world.
            R0: (3, 3) base orientation; w0: (3,) w_WB_W [rad/s].
            feet: (n_feet, 3) or (K, n_feet, 3) world contact points [m].
            schedule: (n_feet, K) bool, True where the foot is in stance at step k.
            reference: states x_1..x_K to track.

        Returns:
            The optimal plan, or a plan with ``fallback=True`` and the reason in ``status``.
        """
        cfg = self.config
        K = cfg.horizon
        t_start = time.perf_counter()
        self.n_solves += 1
        schedule = np.asarray(schedule, dtype=bool)
        n_feet = np.asarray(feet).shape[-2]
        if schedule.shape != (n_feet, K):
            raise ValueError(f"schedule must have shape ({n_feet}, {K}), got {schedule.shape}")
        try:
            A, b = prediction_matrices(cfg.mass, self.inertia_body, p0, v0, R0, w0, feet,
                                       cfg.dt, K, cfg.variant, self.gravity)
            x_ref = self.reference_vector(reference, np.asarray(R0, dtype=float))
        except ValueError as err:
            return self._fallback(schedule, f"invalid_input: {err}", t_start, K, n_feet)
        if not schedule.any():
            return self._fallback(schedule, "no_stance_foot", t_start, K, n_feet)
        qp = assemble_qp(A, b, x_ref, self._weights, self._w_f, schedule, self.N_face,
                         self.b_face)
        x, status, iters = self._solve_qp(qp)
        if self.inject_failure:
            x, status = None, "injected_failure"
        if x is None:
            return self._fallback(schedule, status, t_start, K, n_feet, A, b)
        f_full = np.zeros(A.shape[1])
        f_full[qp.columns] = x
        forces = f_full.reshape(K, n_feet, 3)
        viol = friction_violation(forces, schedule.T, cfg.mu, self.normal, cfg.f_min,
                                  cfg.f_max)
        if not np.all(np.isfinite(forces)) or viol > cfg.constraint_tolerance:
            return self._fallback(schedule, f"{status}_violates_constraints", t_start, K,
                                  n_feet, A, b)
        # Project tiny ADMM residuals onto the bounds so what leaves here satisfies (5).
        forces = self._project(forces, schedule)
        sol = MpcSolution(
            forces=forces,
            states=(A @ forces.reshape(-1) + b).reshape(K, STATE_DIM),
            status=status,
            fallback=False,
            solve_time_s=time.perf_counter() - t_start,
            iterations=iters,
            n_vars=len(qp.columns),
            schedule=schedule,
        )
        self._previous = sol
        return sol

    def reference_vector(self, ref: MpcReference, R0: np.ndarray) -> np.ndarray:
        """Stack x_k^ref = [p, pdot, dtheta_ref = log(R_ref_k R0^T), omega] for k = 1..K."""
        K = self.config.horizon
        p, v = np.asarray(ref.p, float), np.asarray(ref.v, float)
        R, w = np.asarray(ref.R, float), np.asarray(ref.w, float)
        for name, arr, shape in (("p", p, (K, 3)), ("v", v, (K, 3)), ("R", R, (K, 3, 3)),
                                 ("w", w, (K, 3))):
            if arr.shape != shape:
                raise ValueError(f"reference.{name} must have shape {shape}, got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"reference.{name} contains non-finite values")
        dtheta = np.array([log_so3(R[k] @ R0.T) for k in range(K)])
        return np.stack([p, v, dtheta, w], axis=1).reshape(-1)

    # ------------------------------------------------------------------------------
    def _solve_qp(self, qp: QpData):
        n = len(qp.columns)
        prog = self._programs.get(n)
        if prog is None or prog.C.shape != qp.C.shape or not np.array_equal(prog.C, qp.C):
            prog = _DrakeOsqpProgram(n, qp.C)
            self._programs[n] = prog
        prog.cost.evaluator().UpdateCoefficients(qp.H, qp.g, 0.0, is_convex=True)
        prog.constraint.evaluator().UpdateUpperBound(qp.d)
        guess = None
        if self._previous is not None:
            guess = self._shifted_previous_guess(qp.columns)
        result = self._solver.Solve(prog.prog, guess, self._options)
        details = result.get_solver_details()
        iters = int(details.iter)
        status_val = int(details.status_val)
        if not result.is_success():
            return None, f"osqp_failed({result.get_solution_result().name})", iters
        x = result.GetSolution(prog.x)
        if not np.all(np.isfinite(x)):
            return None, "osqp_nonfinite", iters
        return x, ("solved" if status_val == 1 else "solved_inaccurate"), iters

    def _shifted_previous_guess(self, columns) -> np.ndarray:
        prev = self._previous.forces
        shifted = np.concatenate([prev[1:], prev[-1:]], axis=0).reshape(-1)
        return shifted[columns]

    def _project(self, forces, schedule):
        """Clip ADMM residuals (at most ``constraint_tolerance``) so (5) holds exactly."""
        n, o, t = tangent_basis(self.normal)
        basis = np.column_stack([o, t, n])  # world <- contact frame
        local = forces @ basis  # (K, n_feet, 3) in (o, t, n)
        fn = np.clip(local[..., 2], self.config.f_min, self.config.f_max)
        lim = self.config.mu * fn
        local = np.stack([np.clip(local[..., 0], -lim, lim), np.clip(local[..., 1], -lim, lim),
                          fn], axis=-1)
        local[~schedule.T] = 0.0
        return local @ basis.T

    def _fallback(self, schedule, status, t_start, K, n_feet, A=None, b=None) -> MpcSolution:
        cfg = self.config
        self.n_fallbacks += 1
        forces = None
        static = static_forces(schedule, cfg.mass, cfg.f_min, cfg.f_max, self.gravity)
        if self._previous is not None and self._previous.forces.shape == (K, n_feet, 3):
            # The previous plan one step on; its last step filled with the static weight
            # distribution, so consecutive fallbacks end in it rather than in the plan's tail.
            shifted = np.concatenate([self._previous.forces[1:], static[-1:]])
            viol = friction_violation(shifted, schedule.T, cfg.mu, self.normal, cfg.f_min,
                                      cfg.f_max)
            if viol <= 1e-9:
                forces = shifted
        if forces is None:
            forces = static
            status_src = "static"
        else:
            status_src = "shifted"
        states = (A @ forces.reshape(-1) + b).reshape(K, STATE_DIM) if A is not None else \
            np.zeros((K, STATE_DIM))
        sol = MpcSolution(forces=forces, states=states, status=f"{status}; fallback={status_src}",
                          fallback=True, solve_time_s=time.perf_counter() - t_start,
                          schedule=schedule)
        # Successive fallbacks keep shifting the same plan forward in time.
        self._previous = sol
        return sol
