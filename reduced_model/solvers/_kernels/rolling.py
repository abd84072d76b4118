"""Theorem 1 (Eq. 36) and the contact wrench (Eq. 37), as numba code: one state
(:func:`theorem1`, scalar) and a block of states lane by lane (:func:`rhs_block`, vectorised).

The same mathematics as :func:`reduced_model.dynamics.rolling.rolling_terms` (the readable numpy
reference), written without temporary arrays so that one evaluation costs a few hundred
nanoseconds. Three algebraic identities shorten it; each is exact, so the two formulations agree
to rounding:

* ``Xdot w = (0, r_1dot x w_b)``: the top block of ``Xdot`` is ``-w_b^ A`` and ``A w = w_b``.
* ``C w = X^T (I Xdot w) - X^T ad_T^T (I T)`` with ``T = X w``, so Eq. (36) reads
  ``Ibar wdot = X^T Z`` with ``Z = W - I (Xdot w) + ad_T^T (I T)``.
* ``X_i^T Z = a_i . (Z_ang + Z_lin x r_1)`` because the i-th column of ``X`` is
  ``(a_i, r_1 x a_i)``; the same gives ``Ibar``.

The contact-point velocity (Eq. 43-44) is solved in the foot frame, where the shape operator of
the ellipsoid is ``P A^-2 P / |A^-2 u|`` (``P`` the tangent projector), rather than rotating it to
the body frame first. Without spin (``k = 2``) the third column of ``X`` is replaced by a unit
row and column of ``Ibar`` and a zero right-hand side, so that one branch-free body serves both
spin modes (``wdot_z = 0`` exactly).

**Blocks.** A block holds up to :data:`LANES` states as a structure of arrays: row ``r`` of lane
``i`` is element ``r * LANES + i`` of a flat array. The lane index is contiguous and the row
stride a compile-time constant, so LLVM vectorises the lane loop of :func:`rhs_block` (AVX2: four
lanes per instruction; no fast-math flags, :mod:`.jit`). State rows are :data:`STATE_ROWS` (``q``
(4), ``p`` (3), ``r_0`` (2), ``w`` (3; the last one 0 without spin)); a derivative block has
:data:`OUT_ROWS` rows, the state derivative then the floor's force on the body (world frame).

Model parameters travel in one float array ``par`` (layout: :data:`PAR_LEN` entries, see
:func:`reduced_model.solvers.compiled.pack_model`):
``[0:9]`` the rotational block ``J_o = J_c - m c^ c^`` of the spatial inertia (row-major, body
frame, about the body origin), ``[9]`` mass ``m``, ``[10:13]`` CoM ``c`` (body frame), ``[13]``
gravity, ``[14:17]`` foot centre and ``[17:26]`` foot orientation ``R_fb`` (row-major) in the
body frame, ``[26]`` ``cos(max_tilt)``. The spatial inertia of Eq. (1) moved to the body origin
is ``I = [[J_o, m c^], [m c^T, m 1]]`` (:func:`reduced_model.inertia.spatial_inertia`), so
``I (w, v) = (J_o w + m c x v, m (v + w x c))``: 45 operations instead of a 6x6 product's 66.
The semi-axes are separate arguments because they may differ per rollout.
"""

from __future__ import annotations

from math import sqrt

from .jit import callee, inline

PAR_LEN = 27
#: Offsets in ``par`` (the module docstring).
J_O, MASS, COM, GRAV, FOOT_CENTER, FOOT_R, COS_TILT = 0, 9, 10, 13, 14, 17, 26
#: States per block (the lane loop's trip count at most).
LANES = 32
#: Rows of a state block and of a derivative block (the derivative, then the force).
STATE_ROWS = 12
OUT_ROWS = 15


@inline
def quat_matrix(q0, q1, q2, q3):
    """Rotation matrix (row-major 9-tuple) of the quaternion ``(w, x, y, z)``, normalised first."""
    n = sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    w, x, y, z = q0 / n, q1 / n, q2 / n, q3 / n
    return (
        1 - 2 * (y * y + z * z),
        2 * (x * y - w * z),
        2 * (x * z + w * y),
        2 * (x * y + w * z),
        1 - 2 * (x * x + z * z),
        2 * (y * z - w * x),
        2 * (x * z - w * y),
        2 * (y * z + w * x),
        1 - 2 * (x * x + y * y),
    )


@inline
def cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@inline
def solve3(m00, m01, m02, m10, m11, m12, m20, m21, m22, b0, b1, b2):
    """``M x = b`` for a 3x3 matrix by cofactors (``M`` is symmetric positive definite here)."""
    c00 = m11 * m22 - m12 * m21
    c01 = m12 * m20 - m10 * m22
    c02 = m10 * m21 - m11 * m20
    det = m00 * c00 + m01 * c01 + m02 * c02
    x0 = (c00 * b0 + (m02 * m21 - m01 * m22) * b1 + (m01 * m12 - m02 * m11) * b2) / det
    x1 = (c01 * b0 + (m00 * m22 - m02 * m20) * b1 + (m02 * m10 - m00 * m12) * b2) / det
    x2 = (c02 * b0 + (m01 * m20 - m00 * m21) * b1 + (m00 * m11 - m01 * m10) * b2) / det
    return x0, x1, x2


@inline
def foot_point(n0, n1, n2, a0, a1, a2, c, F):
    """:meth:`EllipsoidFoot.point_with_normal`: the point with outward normal ``n`` (body frame).

    ``c``: the foot centre, ``F``: ``R_fb`` (row-major 9-tuple). Returns ``r`` (body) and ``u``
    (foot)."""
    f0 = F[0] * n0 + F[3] * n1 + F[6] * n2  # n_f = R_fb^T n
    f1 = F[1] * n0 + F[4] * n1 + F[7] * n2
    f2 = F[2] * n0 + F[5] * n1 + F[8] * n2
    e0, e1, e2 = a0 * a0 * f0, a1 * a1 * f1, a2 * a2 * f2
    s = sqrt(f0 * e0 + f1 * e1 + f2 * e2)
    u0, u1, u2 = e0 / s, e1 / s, e2 / s
    r0 = c[0] + F[0] * u0 + F[1] * u1 + F[2] * u2
    r1 = c[1] + F[3] * u0 + F[4] * u1 + F[5] * u2
    r2 = c[2] + F[6] * u0 + F[7] * u1 + F[8] * u2
    return r0, r1, r2, u0, u1, u2


@inline
def foot_params(par):
    """The foot's centre (3-tuple) and ``R_fb`` (row-major 9-tuple) from ``par``."""
    c = (par[FOOT_CENTER], par[FOOT_CENTER + 1], par[FOOT_CENTER + 2])
    F = (
        par[FOOT_R], par[FOOT_R + 1], par[FOOT_R + 2], par[FOOT_R + 3], par[FOOT_R + 4], par[FOOT_R + 5],
        par[FOOT_R + 6], par[FOOT_R + 7], par[FOOT_R + 8],
    )  # fmt: skip
    return c, F


@inline
def foot_normal(u0, u1, u2, a0, a1, a2):
    """Unit outward normal in the foot frame at foot-frame point ``u``, and ``|A^-2 u|``."""
    g0, g1, g2 = u0 / (a0 * a0), u1 / (a1 * a1), u2 / (a2 * a2)
    gn = sqrt(g0 * g0 + g1 * g1 + g2 * g2)
    return g0 / gn, g1 / gn, g2 / gn, gn


@inline
def contact_margin(q0, q1, q2, q3, p0, p1, a0, a1, a2, par):
    """Contact point on the floor ``p + R r_1`` (x, y) and the usable-surface margin."""
    R = quat_matrix(q0, q1, q2, q3)
    c, F = foot_params(par)
    r0, r1, r2, u0, u1, u2 = foot_point(-R[6], -R[7], -R[8], a0, a1, a2, c, F)
    nz = foot_normal(u0, u1, u2, a0, a1, a2)[2]
    cx = p0 + R[0] * r0 + R[1] * r1 + R[2] * r2
    cy = p1 + R[3] * r0 + R[4] * r1 + R[5] * r2
    return cx, cy, -nz - par[COS_TILT]


@inline
def _imul(J, m, c, x0, x1, x2, x3, x4, x5):
    """``I x = (J_o w + m c x v, m (v + w x c))`` for ``x = (w, v)``: the spatial inertia (the
    module docstring) times a twist, ``J`` row-major ``J_o``."""
    k0, k1, k2 = cross(c[0], c[1], c[2], x3, x4, x5)
    l0, l1, l2 = cross(x0, x1, x2, c[0], c[1], c[2])
    return (
        J[0] * x0 + J[1] * x1 + J[2] * x2 + m * k0,
        J[3] * x0 + J[4] * x1 + J[5] * x2 + m * k1,
        J[6] * x0 + J[7] * x1 + J[8] * x2 + m * k2,
        m * (x3 + l0),
        m * (x4 + l1),
        m * (x5 + l2),
    )


@inline
def _ibar_col(J, m, c, R, a0, a1, a2, r0, r1, r2):
    """``X^T I X_j`` (3 entries, one per floor axis) for column ``X_j = (a_j, r_1 x a_j)``,
    ``a_j = (a0, a1, a2)`` (row ``j`` of ``R``)."""
    s0, s1, s2 = cross(r0, r1, r2, a0, a1, a2)
    o = _imul(J, m, c, a0, a1, a2, s0, s1, s2)
    t0, t1, t2 = cross(o[3], o[4], o[5], r0, r1, r2)
    t0, t1, t2 = o[0] + t0, o[1] + t1, o[2] + t2
    return (
        R[0] * t0 + R[1] * t1 + R[2] * t2,
        R[3] * t0 + R[4] * t1 + R[5] * t2,
        R[6] * t0 + R[7] * t1 + R[8] * t2,
    )


@inline
def theorem1(q0, q1, q2, q3, w0, w1, w2, a0, a1, a2, par, spin):
    """The state derivative of Theorem 1 at one state and the floor's force on the body, under
    gravity alone (:func:`theorem1_applied` without an applied wrench)."""
    return theorem1_applied(
        q0, q1, q2, q3, w0, w1, w2, a0, a1, a2, par, spin, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    )


@inline
def theorem1_applied(
    q0, q1, q2, q3, w0, w1, w2, a0, a1, a2, par, spin, wt0, wt1, wt2, wf0, wf1, wf2
):
    """The state derivative of Theorem 1 at one state and the floor's force on the body, with the
    wrench ``W`` of Eq. (36) gravity plus the applied wrench ``(wt, wf)`` (body frame, about the
    body origin: torque, then force; a push-off, a measured hip wrench).

    ``q``: orientation (stored, unnormalised), ``w``: rolling velocities (``w2`` ignored unless
    ``spin``), ``a``: the foot's semi-axes. Returns ``(qdot (4), pdot (3), r_0dot (2), wdot (3),
    f (3))``: ``f`` the floor's force in the world frame from the constraint wrench of Eq. (37),
    ``W_c = I Tdot - ad_T^T I T - W``."""
    J = (
        par[J_O], par[J_O + 1], par[J_O + 2], par[J_O + 3], par[J_O + 4], par[J_O + 5], par[J_O + 6],
        par[J_O + 7], par[J_O + 8],
    )  # fmt: skip
    m, cm = par[MASS], (par[COM], par[COM + 1], par[COM + 2])
    fc, F = foot_params(par)
    F0, F1, F2, F3, F4, F5, F6, F7, F8 = F
    k3 = 1.0 if spin else 0.0
    w2 = w2 * k3
    R = quat_matrix(q0, q1, q2, q3)
    n0, n1, n2 = -R[6], -R[7], -R[8]  # g_1 = -R^T e_z (body frame)
    r0, r1, r2, u0, u1, u2 = foot_point(n0, n1, n2, a0, a1, a2, fc, F)
    # w_b = A w with a_i = R^T e_i (row i of R): the body's angular velocity in the body frame
    b0 = R[0] * w0 + R[3] * w1 + R[6] * w2
    b1 = R[1] * w0 + R[4] * w1 + R[7] * w2
    b2 = R[2] * w0 + R[5] * w1 + R[8] * w2
    v0, v1, v2 = cross(r0, r1, r2, b0, b1, b2)  # v_b = r_1 x w_b (no slip)
    # Eq. (43)-(44) in the foot frame: (S_f + n_f n_f^T) x = R_fb^T (-w_b x g_1)
    m0, m1, m2, gn = foot_normal(u0, u1, u2, a0, a1, a2)
    d0, d1, d2 = 1.0 / (a0 * a0 * gn), 1.0 / (a1 * a1 * gn), 1.0 / (a2 * a2 * gn)
    p00, p01, p02 = 1.0 - m0 * m0, -m0 * m1, -m0 * m2
    p11, p12, p22 = 1.0 - m1 * m1, -m1 * m2, 1.0 - m2 * m2
    f0 = F0 * n0 + F3 * n1 + F6 * n2
    f1 = F1 * n0 + F4 * n1 + F7 * n2
    f2 = F2 * n0 + F5 * n1 + F8 * n2
    s00 = p00 * d0 * p00 + p01 * d1 * p01 + p02 * d2 * p02 + f0 * f0
    s01 = p00 * d0 * p01 + p01 * d1 * p11 + p02 * d2 * p12 + f0 * f1
    s02 = p00 * d0 * p02 + p01 * d1 * p12 + p02 * d2 * p22 + f0 * f2
    s11 = p01 * d0 * p01 + p11 * d1 * p11 + p12 * d2 * p12 + f1 * f1
    s12 = p01 * d0 * p02 + p11 * d1 * p12 + p12 * d2 * p22 + f1 * f2
    s22 = p02 * d0 * p02 + p12 * d1 * p12 + p22 * d2 * p22 + f2 * f2
    h0, h1, h2 = cross(b0, b1, b2, n0, n1, n2)
    h0, h1, h2 = -h0, -h1, -h2
    e0 = F0 * h0 + F3 * h1 + F6 * h2
    e1 = F1 * h0 + F4 * h1 + F7 * h2
    e2 = F2 * h0 + F5 * h1 + F8 * h2
    x0, x1, x2 = solve3(s00, s01, s02, s01, s11, s12, s02, s12, s22, e0, e1, e2)
    rd0 = F0 * x0 + F1 * x1 + F2 * x2  # r_1dot = R_fb x (body frame)
    rd1 = F3 * x0 + F4 * x1 + F5 * x2
    rd2 = F6 * x0 + F7 * x1 + F8 * x2
    # Z = W - I (Xdot w) + ad_T^T (I T), Xdot w = (0, r_1dot x w_b)
    ud0, ud1, ud2 = cross(rd0, rd1, rd2, b0, b1, b2)
    IT = _imul(J, m, cm, b0, b1, b2, v0, v1, v2)
    IU = _imul(J, m, cm, 0.0, 0.0, 0.0, ud0, ud1, ud2)
    mg = m * par[GRAV]
    fb0, fb1, fb2 = -mg * R[6], -mg * R[7], -mg * R[8]  # gravity, body frame
    tg0, tg1, tg2 = cross(cm[0], cm[1], cm[2], fb0, fb1, fb2)
    # W = gravity + the applied wrench
    tg0, tg1, tg2 = tg0 + wt0, tg1 + wt1, tg2 + wt2
    fb0, fb1, fb2 = fb0 + wf0, fb1 + wf1, fb2 + wf2
    c0, c1, c2 = cross(b0, b1, b2, IT[0], IT[1], IT[2])
    k0, k1, k2 = cross(v0, v1, v2, IT[3], IT[4], IT[5])
    l0, l1, l2 = cross(b0, b1, b2, IT[3], IT[4], IT[5])
    za0, za1, za2 = tg0 - IU[0] - c0 - k0, tg1 - IU[1] - c1 - k1, tg2 - IU[2] - c2 - k2
    zl0, zl1, zl2 = fb0 - IU[3] - l0, fb1 - IU[4] - l1, fb2 - IU[5] - l2
    t0, t1, t2 = cross(zl0, zl1, zl2, r0, r1, r2)
    t0, t1, t2 = za0 + t0, za1 + t1, za2 + t2
    q0_ = R[0] * t0 + R[1] * t1 + R[2] * t2  # X^T Z, one entry per floor axis
    q1_ = R[3] * t0 + R[4] * t1 + R[5] * t2
    q2_ = (R[6] * t0 + R[7] * t1 + R[8] * t2) * k3
    # Ibar = X^T I X: column j is X^T (I X_j), X_j = (a_j, r_1 x a_j); without spin its third
    # row and column are those of the identity
    i00, i10, i20 = _ibar_col(J, m, cm, R, R[0], R[1], R[2], r0, r1, r2)
    i01, i11, i21 = _ibar_col(J, m, cm, R, R[3], R[4], R[5], r0, r1, r2)
    i02, i12, i22 = _ibar_col(J, m, cm, R, R[6], R[7], R[8], r0, r1, r2)
    i20, i21, i02, i12 = i20 * k3, i21 * k3, i02 * k3, i12 * k3
    i22 = i22 * k3 + (1.0 - k3)
    wd0, wd1, wd2 = solve3(i00, i01, i02, i10, i11, i12, i20, i21, i22, q0_, q1_, q2_)
    # Eq. (37): Tdot = X wdot + Xdot w = (al, r_1 x al + r_1dot x w_b), al = A wdot
    al0 = R[0] * wd0 + R[3] * wd1 + R[6] * wd2
    al1 = R[1] * wd0 + R[4] * wd1 + R[7] * wd2
    al2 = R[2] * wd0 + R[5] * wd1 + R[8] * wd2
    s0, s1, s2 = cross(r0, r1, r2, al0, al1, al2)
    ITd = _imul(J, m, cm, al0, al1, al2, s0 + ud0, s1 + ud1, s2 + ud2)
    # linear part of W_c = I Tdot - ad_T^T I T - W: (I Tdot)_lin + w_b x (I T)_lin - f_b
    fc0, fc1, fc2 = ITd[3] + l0 - fb0, ITd[4] + l1 - fb1, ITd[5] + l2 - fb2
    # qdot = q (0, w_b) / 2 with the stored (unnormalised) q, pdot = R v_b, r_0dot = (R r_1dot)_xy
    return (
        0.5 * (-q1 * b0 - q2 * b1 - q3 * b2),
        0.5 * (q0 * b0 + q2 * b2 - q3 * b1),
        0.5 * (q0 * b1 - q1 * b2 + q3 * b0),
        0.5 * (q0 * b2 + q1 * b1 - q2 * b0),
        R[0] * v0 + R[1] * v1 + R[2] * v2,
        R[3] * v0 + R[4] * v1 + R[5] * v2,
        R[6] * v0 + R[7] * v1 + R[8] * v2,
        R[0] * rd0 + R[1] * rd1 + R[2] * rd2,
        R[3] * rd0 + R[4] * rd1 + R[5] * rd2,
        wd0,
        wd1,
        wd2,
        R[0] * fc0 + R[1] * fc1 + R[2] * fc2,
        R[3] * fc0 + R[4] * fc1 + R[5] * fc2,
        R[6] * fc0 + R[7] * fc1 + R[8] * fc2,
    )


@callee
def rhs_block(X, S, par, spin, nl, D):
    """Theorem 1 for lanes ``0 .. nl - 1`` of the state block ``X`` (semi-axes block ``S``, 3
    rows): the derivative block ``D`` (:data:`OUT_ROWS` rows)."""
    L = LANES
    for i in range(nl):
        out = theorem1(
            X[i], X[L + i], X[2 * L + i], X[3 * L + i], X[9 * L + i], X[10 * L + i],
            X[11 * L + i], S[i], S[L + i], S[2 * L + i], par, spin,
        )  # fmt: skip
        D[i] = out[0]
        D[L + i] = out[1]
        D[2 * L + i] = out[2]
        D[3 * L + i] = out[3]
        D[4 * L + i] = out[4]
        D[5 * L + i] = out[5]
        D[6 * L + i] = out[6]
        D[7 * L + i] = out[7]
        D[8 * L + i] = out[8]
        D[9 * L + i] = out[9]
        D[10 * L + i] = out[10]
        D[11 * L + i] = out[11]
        D[12 * L + i] = out[12]
        D[13 * L + i] = out[13]
        D[14 * L + i] = out[14]


@callee
def margin_block(X, S, par, nl, M):
    """:func:`contact_margin` for lanes ``0 .. nl - 1`` of the state block ``X``: rows ``x``,
    ``y`` and margin of ``M``."""
    L = LANES
    for i in range(nl):
        cx, cy, m = contact_margin(
            X[i], X[L + i], X[2 * L + i], X[3 * L + i], X[4 * L + i], X[5 * L + i],
            S[i], S[L + i], S[2 * L + i], par,
        )  # fmt: skip
        M[i] = cx
        M[L + i] = cy
        M[2 * L + i] = m


@callee
def all_finite(x):
    for v in x:
        if not (v - v == 0.0):
            return False
    return True
