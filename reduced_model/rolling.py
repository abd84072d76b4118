"""Rolling without slip of a rigid body (a locked biped) on a convex foot over a flat floor.

Kinematics: Eq. (32)-(35) and (42)-(44). Dynamics: Theorem 1, Eq. (36). The model is written over
leading batch dimensions so that one code path integrates a single body (:func:`simulate_rolling`,
adaptive DOP853 with events) or a whole parameter sweep at once (:mod:`reduced_model.fast`).

Choice of the basis ``X(r)`` of Eq. (35)
    The columns are unit rotations about the floor's x, y and z axes through the contact point,
    expressed in the body frame: ``T_i = (a_i, r_1 x a_i)`` with ``a_i = R^T e_i``. The coordinates
    ``w`` are then the body's angular velocity in the world (floor) frame, and ``w_z`` is the spin
    about the contact normal, which is what a torsional-friction contact suppresses. The no-spin
    mode of Section V keeps only the first two columns. Because the axes are the floor's rather than
    the body's, ``Xdot`` has, besides the term ``dX/dr r_1dot`` of Eq. (42), the term from the body
    turning under fixed floor axes (``a_i dot = -w_b x a_i``).

Reading of ``ad`` in Eq. (36)-(41)
    In ``C = X^T I Xdot - X^T ad_{Xw}(I X)`` the operator acting on the momentum ``I X w`` is the
    dual (co-adjoint) action, ``ad_{Xw}^T``, as in Eq. (7): ``dP/dt = ad_T^T P + W``.

State vector (per batch element): ``[q (4, w x y z), p (3), r_0 (2), w (k)]`` with ``q, p`` the
body pose in the world, ``r_0`` the contact trail on the floor integrated from Eq. (32)-(34) and
``w`` the rolling velocities of Eq. (35) (``k = 3`` free spin, ``k = 2`` no spin).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from . import _batch as B
from .body import GRAVITY, RigidBody
from .foot import FootSurface
from .spatial import matrix_to_quat, quat_normalize, quat_to_matrix

__all__ = [
    "SPIN_MODES",
    "n_rolling_dofs",
    "RollingTerms",
    "rolling_terms",
    "rolling_rhs",
    "contact_point_velocity",
    "twist_basis",
    "initial_state",
    "RollingResult",
    "simulate_rolling",
    "StopReason",
]

SPIN_MODES = ("free", "no_spin")

Q, P, R0, W = slice(0, 4), slice(4, 7), slice(7, 9), slice(9, None)


def n_rolling_dofs(spin: str) -> int:
    """Number of columns of ``X`` (Eq. 35): 3 with free spin, 2 without rotation about ``w_z``."""
    if spin == "free":
        return 3
    if spin == "no_spin":
        return 2
    raise ValueError(f"unknown spin mode {spin!r}; expected one of {SPIN_MODES}")


def twist_basis(R_b0: np.ndarray, r_1: np.ndarray, k: int = 3) -> np.ndarray:
    """Eq. (35): ``X(r)``, whose columns are unit rotations about the floor axes through ``r_1``.

    ``R_b0``: body orientation(s) ``(..., 3, 3)``; ``r_1``: contact point in the body frame.
    Returns ``(..., 6, k)``: ``T_b0_b = X w`` with ``w`` the angular velocity in the floor frame.
    """
    A = B.transpose(R_b0)[..., :, :k]  # a_i = R^T e_i as columns
    return np.concatenate([A, B.matmul(B.hat(r_1), A)], axis=-2)


def contact_point_velocity(S: np.ndarray, n: np.ndarray, w_b: np.ndarray) -> np.ndarray:
    """Eq. (43)-(44): the unique ``r_1dot`` with ``g_1* r_1dot = -w_b x g_1`` and ``g_1^T r_1dot = 0``.

    ``g_1* + g_1 g_1^T`` maps the tangent plane onto itself through ``g_1*`` and the normal onto
    itself, so it is invertible for a strictly convex foot and gives the solution in one solve.
    """
    rhs = -B.cross(w_b, n)
    M = S + n[..., :, None] * n[..., None, :]
    return np.linalg.solve(M, rhs[..., None])[..., 0]


@dataclass
class RollingTerms:
    """Every intermediate of Theorem 1 at a state, for inspection, tests and the fast path."""

    R: np.ndarray  # body orientation (..., 3, 3)
    r_1: np.ndarray  # contact point on the foot, body frame
    g_1: np.ndarray  # outward foot normal at the contact, body frame (= -R^T e_z)
    S: np.ndarray  # shape operator g_1*
    X: np.ndarray  # Eq. 35 basis (..., 6, k)
    Xdot: np.ndarray  # its time derivative
    T: np.ndarray  # body twist T_b0_b = X w (..., 6)
    r_1dot: np.ndarray  # Eq. 43-44
    Ibar: np.ndarray  # X^T I X
    C: np.ndarray  # Eq. 36
    W: np.ndarray  # external wrench on the body, body frame, about the body origin
    wdot: np.ndarray


def _ad_matrix(T: np.ndarray) -> np.ndarray:
    """Batched ``ad_T = [[w^, 0], [v^, w^]]``."""
    out = np.zeros(T.shape[:-1] + (6, 6))
    Wh = B.hat(T[..., :3])
    out[..., :3, :3] = Wh
    out[..., 3:, 3:] = Wh
    out[..., 3:, :3] = B.hat(T[..., 3:])
    return out


def gravity_wrench(R: np.ndarray, mass, com, g: float = GRAVITY) -> np.ndarray:
    """Gravity as a body-frame wrench about the body origin: ``(c x f_b, f_b)``, ``f_b = -m g R^T e_z``."""
    f_b = -np.asarray(mass)[..., None] * g * R[..., 2, :]
    return np.concatenate([B.cross(com, f_b), f_b], axis=-1)


def rolling_terms(
    y: np.ndarray,
    inertia: np.ndarray,
    mass,
    com: np.ndarray,
    foot: FootSurface,
    k: int,
    *,
    g: float = GRAVITY,
    W_applied: np.ndarray | None = None,
) -> RollingTerms:
    """Evaluate Theorem 1 (Eq. 36) at state(s) ``y``.

    ``Ibar wdot + C w = X^T W`` with ``Ibar = X^T I X`` and
    ``C = X^T I Xdot - X^T ad_{Xw}^T I X``; ``W`` is gravity plus ``W_applied`` (body frame, about
    the body origin, (torque, force)).
    """
    q = y[..., Q]
    w = y[..., 9 : 9 + k]
    R = B.quat_to_matrix(q)
    g_1 = -R[..., 2, :]
    r_1 = foot.point_with_normal(g_1)
    S = foot.shape_operator(r_1)
    X = twist_basis(R, r_1, k)
    T = B.matvec(X, w)
    w_b = T[..., :3]
    r_1dot = contact_point_velocity(S, g_1, w_b)
    A = X[..., :3, :]
    Adot = -B.matmul(B.hat(w_b), A)
    Xdot = np.concatenate([Adot, B.matmul(B.hat(r_1dot), A) + B.matmul(B.hat(r_1), Adot)], axis=-2)
    IX = B.matmul(inertia, X)
    XT = B.transpose(X)
    Ibar = B.matmul(XT, IX)
    C = B.matmul(XT, B.matmul(inertia, Xdot)) - B.matmul(
        XT, B.matmul(B.transpose(_ad_matrix(T)), IX)
    )
    W = gravity_wrench(R, mass, com, g)
    if W_applied is not None:
        W = W + W_applied
    rhs = B.matvec(XT, W) - B.matvec(C, w)
    wdot = np.linalg.solve(Ibar, rhs[..., None])[..., 0]
    return RollingTerms(R, r_1, g_1, S, X, Xdot, T, r_1dot, Ibar, C, W, wdot)


def rolling_rhs(terms: RollingTerms, y: np.ndarray) -> np.ndarray:
    """State derivative from :func:`rolling_terms`: ``qdot = q (0, w_b) / 2``, ``pdot = R v_b``,
    ``r_0dot = R r_1dot`` (Eq. 32 on a flat floor), ``wdot`` from Eq. (36)."""
    qdot = B.quat_derivative_body(y[..., Q], terms.T[..., :3])
    pdot = B.matvec(terms.R, terms.T[..., 3:])
    r0dot = B.matvec(terms.R, terms.r_1dot)[..., :2]
    return np.concatenate([qdot, pdot, r0dot, terms.wdot], axis=-1)


def contact_wrench(terms: RollingTerms, inertia: np.ndarray) -> np.ndarray:
    """The constraint wrench ``W_c`` of Eq. (37), recovered from the motion: body frame, about the
    body origin. ``W_c = I Tdot - ad_T^T I T - W`` with ``Tdot = X wdot + Xdot w``."""
    k = terms.X.shape[-1]
    w = _w_from_T(terms, k)
    Tdot = B.matvec(terms.X, terms.wdot) + B.matvec(terms.Xdot, w)
    IT = B.matvec(inertia, terms.T)
    gyro = B.matvec(B.transpose(_ad_matrix(terms.T)), IT)
    return B.matvec(inertia, Tdot) - gyro - terms.W


def _w_from_T(terms: RollingTerms, k: int) -> np.ndarray:
    # w = world angular velocity restricted to the kept axes (X's top block is R^T[:, :k]).
    return B.matvec(terms.R, terms.T[..., :3])[..., :k]


# ----------------------------------------------------------------------------------------------
# Reference integrator with events
# ----------------------------------------------------------------------------------------------


class StopReason:
    DURATION = "duration"
    LEFT_SURFACE = "left_usable_surface"
    TIP_OVER = "tip_over"
    LIFT_OFF = "lift_off"
    FRICTION = "friction_cone_exceeded"
    STRIKE = "foot_strike"
    NON_FINITE = "non_finite_state"
    SOLVER = "solver_failure"


def initial_state(
    body: RigidBody,
    stance: str,
    orientation,
    angular_velocity,
    *,
    spin: str = "free",
    contact=None,
    position=None,
    height_tol: float = 1e-9,
) -> np.ndarray:
    """State vector for a body resting on foot ``stance`` with ``orientation`` (quaternion
    ``(w, x, y, z)`` or 3x3) and world angular velocity ``angular_velocity`` (rad/s).

    Give either the contact point on the floor ``contact = (x, y)`` or ``(x, y, z)`` with ``z = 0``,
    or the body ``position`` (its origin in the world). A position that makes the foot penetrate or
    float above the floor by more than ``height_tol`` metres is an error, not silently corrected.
    """
    k = n_rolling_dofs(spin)
    foot = body.foot(stance)
    o = np.asarray(orientation, dtype=float)
    if o.shape == (4,):
        if not np.all(np.isfinite(o)) or np.linalg.norm(o) < 1e-12:
            raise ValueError(f"initial orientation quaternion is invalid: {o.tolist()}")
        Rm = quat_to_matrix(quat_normalize(o))
    elif o.shape == (3, 3):
        Rm = o
    else:
        raise ValueError(
            f"initial orientation must be a quaternion (w, x, y, z), got shape {o.shape}"
        )
    w = np.asarray(angular_velocity, dtype=float)
    if w.shape != (3,) or not np.all(np.isfinite(w)):
        raise ValueError(
            f"initial angular_velocity must be a finite 3-vector (rad/s, world), got {w.tolist()}"
        )
    if k == 2 and abs(w[2]) > 1e-12:
        raise ValueError(
            f"spin mode 'no_spin' forbids rotation about the floor normal, but the initial "
            f"angular_velocity has w_z = {w[2]} rad/s"
        )
    r_1 = foot.contact_point(Rm)
    if (contact is None) == (position is None):
        raise ValueError("give exactly one of `contact` (on the floor) or `position` (body origin)")
    if contact is not None:
        c = np.asarray(contact, dtype=float)
        if c.shape == (3,):
            if abs(c[2]) > height_tol:
                state = "floats above" if c[2] > 0 else "penetrates"
                raise ValueError(
                    f"initial contact point z = {c[2]} m {state} the floor (tolerance {height_tol} m)"
                )
            c = c[:2]
        if c.shape != (2,):
            raise ValueError(
                f"initial contact must be (x, y) or (x, y, 0), got {np.asarray(contact).tolist()}"
            )
        p = np.array([c[0], c[1], 0.0]) - Rm @ r_1
    else:
        p = np.asarray(position, dtype=float)
        if p.shape != (3,):
            raise ValueError(f"initial position must be a 3-vector, got shape {p.shape}")
        h = p[2] + Rm[2] @ r_1
        if abs(h) > height_tol:
            state = "floats above" if h > 0 else "penetrates"
            raise ValueError(
                f"initial position puts foot {stance!r} at height {h:.3g} m: it {state} the floor "
                f"(tolerance {height_tol} m)"
            )
        c = (p + Rm @ r_1)[:2]
    for name, other in body.feet.items():
        if name == stance:
            continue
        h = p[2] + Rm[2] @ other.contact_point(Rm)
        if h < -height_tol:
            raise ValueError(f"initial state puts foot {name!r} {-h:.3g} m below the floor")
    return np.concatenate([matrix_to_quat(Rm), p, c, w[:k]])


@dataclass
class RollingResult:
    """A rolling run: samples, stop reason and the quantities needed for a summary."""

    t: np.ndarray
    y: np.ndarray
    spin: str
    stance: str
    stop_reason: str
    stop_time: float
    message: str
    body: RigidBody
    g: float
    table: pd.DataFrame = field(repr=False, default=None)
    n_rhs: int = 0

    @property
    def final_contact(self) -> np.ndarray:
        return self.table[["contact_floor_x_m", "contact_floor_y_m"]].to_numpy()[-1]

    def summary(self) -> dict:
        tab = self.table
        E = tab["energy_J"].to_numpy()
        return {
            "stop_reason": self.stop_reason,
            "stop_time_s": float(self.stop_time),
            "message": self.message,
            "final_contact_floor_m": self.final_contact.tolist(),
            "final_contact_foot_m": tab[
                ["contact_foot_x_m", "contact_foot_y_m", "contact_foot_z_m"]
            ]
            .to_numpy()[-1]
            .tolist(),
            "energy_initial_J": float(E[0]),
            "energy_drift_rel": float(np.max(np.abs(E - E[0])) / abs(E[0])),
            "max_height_residual_m": float(tab["height_residual_m"].abs().max()),
            "max_slip_speed_m_s": float(tab["slip_speed_m_s"].max()),
            "max_trail_residual_m": float(tab["trail_residual_m"].max()),
            "min_normal_force_N": float(tab["normal_force_N"].min()),
            "max_friction_ratio": float(tab["friction_ratio"].max()),
            "n_rhs_evaluations": int(self.n_rhs),
        }


def _state_table(body: RigidBody, stance: str, k: int, t, Y, g, W_applied_fn) -> pd.DataFrame:
    foot = body.foot(stance)
    I = body.inertia
    Wa = None
    if W_applied_fn is not None:
        Wa = np.stack([W_applied_fn(ti, yi) for ti, yi in zip(t, Y, strict=True)])
    terms = rolling_terms(Y, I, body.mass, body.com, foot, k, g=g, W_applied=Wa)
    R = terms.R
    p = Y[:, P]
    r0_geo = p + B.matvec(R, terms.r_1)
    com_w = p + B.matvec(R, np.broadcast_to(body.com, p.shape))
    w_world = B.matvec(R, terms.T[:, :3])
    KE = 0.5 * B.dot(terms.T, B.matvec(I, terms.T))
    PE = body.mass * g * com_w[:, 2]
    Wc = contact_wrench(terms, I)
    f_world = B.matvec(R, Wc[:, 3:])
    fn = f_world[:, 2]
    ft = np.linalg.norm(f_world[:, :2], axis=1)
    slip = np.linalg.norm(B.matvec(R, terms.T[:, 3:] + B.cross(terms.T[:, :3], terms.r_1)), axis=1)
    cols = {
        "t_s": t,
        "q_w": Y[:, 0],
        "q_x": Y[:, 1],
        "q_y": Y[:, 2],
        "q_z": Y[:, 3],
        "p_x_m": p[:, 0],
        "p_y_m": p[:, 1],
        "p_z_m": p[:, 2],
        "w_x_rad_s": w_world[:, 0],
        "w_y_rad_s": w_world[:, 1],
        "w_z_rad_s": w_world[:, 2],
        "v_b_x_m_s": terms.T[:, 3],
        "v_b_y_m_s": terms.T[:, 4],
        "v_b_z_m_s": terms.T[:, 5],
        "com_x_m": com_w[:, 0],
        "com_y_m": com_w[:, 1],
        "com_z_m": com_w[:, 2],
        "contact_foot_x_m": terms.r_1[:, 0],
        "contact_foot_y_m": terms.r_1[:, 1],
        "contact_foot_z_m": terms.r_1[:, 2],
        "contact_floor_x_m": r0_geo[:, 0],
        "contact_floor_y_m": r0_geo[:, 1],
        "trail_int_x_m": Y[:, 7],
        "trail_int_y_m": Y[:, 8],
        "kinetic_J": KE,
        "potential_J": PE,
        "energy_J": KE + PE,
        "normal_force_N": fn,
        "tangential_force_N": ft,
        "friction_ratio": np.where(fn > 0, ft / np.maximum(fn, 1e-300), np.inf),
        "height_residual_m": r0_geo[:, 2],
        "slip_speed_m_s": slip,
        "trail_residual_m": np.linalg.norm(Y[:, 7:9] - r0_geo[:, :2], axis=1),
    }
    return pd.DataFrame(cols)


def simulate_rolling(
    body: RigidBody,
    stance: str,
    y0: np.ndarray,
    *,
    spin: str = "free",
    duration: float = 1.0,
    sample_dt: float | None = 0.01,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    g: float = GRAVITY,
    applied_wrench: Callable[[float, np.ndarray], np.ndarray] | None = None,
    strike_feet: tuple[str, ...] | None = None,
    stop_on_strike: bool = True,
    max_lean_deg: float = 60.0,
    friction: float | None = None,
    t0: float = 0.0,
    max_step: float = np.inf,
    strike_tol: float = 1e-9,
) -> RollingResult:
    """Integrate Theorem 1 (Eq. 36) from state ``y0`` (see :func:`initial_state`) with DOP853.

    The run stops with a stated reason when the model's assumptions end: the contact leaves the
    foot's usable surface, the body leans more than ``max_lean_deg`` from the vertical through the
    contact (tip-over), the normal contact force would become negative (lift-off), the tangential
    force would leave the friction cone of coefficient ``friction`` (if given), another foot in
    ``strike_feet`` (default: every other foot of the body) reaches the floor, the state turns
    non-finite, or ``duration`` is reached.

    ``applied_wrench(t, y)``: optional extra wrench on the body, body frame, about the body origin,
    (torque, force), e.g. ankle actuation (Section IV-C).
    """
    k = n_rolling_dofs(spin)
    foot = body.foot(stance)
    y0 = np.asarray(y0, dtype=float)
    if y0.shape != (9 + k,):
        raise ValueError(f"state must have length {9 + k} for spin mode {spin!r}, got {y0.shape}")
    if not np.isfinite(duration) or duration <= 0:
        raise ValueError(f"duration must be a positive number of seconds, got {duration}")
    if sample_dt is not None and not sample_dt > 0:
        raise ValueError(f"sample_dt must be positive, got {sample_dt}")
    if friction is not None and not friction > 0:
        raise ValueError(f"friction coefficient must be positive, got {friction}")
    if strike_feet is None:
        strike_feet = tuple(n for n in body.feet if n != stance)
    others = [body.foot(n) for n in strike_feet]
    I = body.inertia
    counter = {"n": 0}

    def terms_at(t, y):
        Wa = None if applied_wrench is None else np.asarray(applied_wrench(t, y), dtype=float)
        return rolling_terms(y, I, body.mass, body.com, foot, k, g=g, W_applied=Wa)

    class _NonFinite(Exception):
        pass

    def rhs(t, y):
        counter["n"] += 1
        if not np.all(np.isfinite(y)):
            raise _NonFinite(t)
        tm = terms_at(t, y)
        dy = rolling_rhs(tm, y)
        if not np.all(np.isfinite(dy)):
            raise _NonFinite(t)
        return dy

    def ev_surface(t, y):
        R = quat_to_matrix(quat_normalize(y[Q]))
        return float(foot.usable_margin(foot.contact_point(R)))

    cos_lean = np.cos(np.radians(max_lean_deg))

    def ev_lean(t, y):
        R = quat_to_matrix(quat_normalize(y[Q]))
        d = R @ (body.com - foot.contact_point(R))
        return float(d[2] / np.linalg.norm(d) - cos_lean)

    def _force(t, y):
        tm = terms_at(t, y)
        return tm.R @ contact_wrench(tm, I)[3:]

    def ev_lift(t, y):
        return float(_force(t, y)[2])

    def ev_friction(t, y):
        f = _force(t, y)
        return float(friction * f[2] - np.linalg.norm(f[:2]))

    events, names = [], []
    for fn, name in (
        (ev_surface, StopReason.LEFT_SURFACE),
        (ev_lean, StopReason.TIP_OVER),
        (ev_lift, StopReason.LIFT_OFF),
    ):
        fn.terminal, fn.direction = True, -1
        events.append(fn)
        names.append(name)
    if friction is not None:
        ev_friction.terminal, ev_friction.direction = True, -1
        events.append(ev_friction)
        names.append(StopReason.FRICTION)
    for nm, other in zip(strike_feet, others, strict=True):

        def ev_strike(t, y, other=other):
            R = quat_to_matrix(quat_normalize(y[Q]))
            return float(y[6] + R[2] @ other.contact_point(R))

        ev_strike.terminal, ev_strike.direction = stop_on_strike, -1
        events.append(ev_strike)
        names.append(f"{StopReason.STRIKE}:{nm}")

    for ev, name in zip(events, names, strict=True):
        v0 = ev(t0, y0)
        # A foot that has just been left after an impact starts on the floor (height ~0, rising).
        slack = strike_tol if name.startswith(StopReason.STRIKE) else 0.0
        if v0 < -slack:
            raise ValueError(
                f"initial state already violates the condition '{name}' (value {v0:.3g})"
            )

    t_end = t0 + duration
    reason, message = StopReason.DURATION, "reached the requested duration"
    # Event functions are evaluated at every accepted step; this one records the last accepted
    # (finite) time, so that a run whose state turns non-finite can be re-integrated up to it.
    accepted = {"t": t0}

    def ev_track(t, y):
        if np.all(np.isfinite(y)):
            accepted["t"] = max(accepted["t"], t)
        return 1.0

    def integrate(t_stop_at):
        return solve_ivp(
            rhs,
            (t0, t_stop_at),
            y0,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            dense_output=True,
            events=[*events, ev_track],
            max_step=max_step,
        )

    try:
        sol = integrate(t_end)
    except _NonFinite as exc:
        t_bad = float(exc.args[0])
        t_ok = accepted["t"]
        if t_ok <= t0:
            raise RuntimeError(
                f"rolling state became non-finite at t = {t_bad} s, before the first accepted step"
            ) from None
        sol = integrate(t_ok)  # deterministic: the same accepted steps, now ending before t_bad
        sol.status = 2
        reason = StopReason.NON_FINITE
        message = (
            f"the state became non-finite at t = {t_bad:.6f} s; trajectory kept up to the "
            f"last accepted step, t = {t_ok:.6f} s"
        )
    if sol.status == -1:
        reason, message = StopReason.SOLVER, sol.message
    t_stop = float(sol.t[-1])
    if sol.status == 1:
        hits = [(te[0], i) for i, te in enumerate(sol.t_events[: len(events)]) if len(te)]
        t_hit, idx = min(hits)
        reason = names[idx]
        message = f"event '{reason}' at t = {t_hit:.6f} s"
        t_stop = float(t_hit)
    dense = sol.sol

    if sample_dt is None:
        ts = sol.t
    else:
        n = int(np.floor((t_stop - t0) / sample_dt + 1e-9))
        ts = t0 + sample_dt * np.arange(n + 1)
        if ts[-1] < t_stop - 1e-12:
            ts = np.append(ts, t_stop)
    Y = dense(ts).T if len(ts) > 1 else y0[None, :]
    if sol.status == 1:
        Y[-1] = sol.y_events[idx][0]
    table = _state_table(body, stance, k, ts, Y, g, applied_wrench)
    return RollingResult(ts, Y, spin, stance, reason, t_stop, message, body, g, table, counter["n"])
