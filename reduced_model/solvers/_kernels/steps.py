"""Theorem 1 with an applied wrench for a batch of walking steps, each with its own locked body:
the right-hand side that :mod:`reduced_model.solvers.compiled_steps` integrates (the loop, the
law's callbacks and the strike refinement stay in Python, the mathematics is compiled).

:func:`phase_terms` evaluates one state of each phase (:func:`~.rolling.theorem1_applied`) and
what the step integrator reads beside the derivative: the floor's force, the body orientation,
the contact point on the sole and on the floor, the body's angular velocity and the usable-surface
margin (rows: :data:`ROWS`). :func:`quat_matrices` gives the orientations that the law's applied
wrench is computed from, before the evaluation.
"""

from __future__ import annotations

from .jit import entry
from .rolling import contact_margin, foot_params, foot_point, quat_matrix, theorem1_applied

#: Offsets of one phase's row of :func:`phase_terms`' output: the state derivative (12; the
#: last 0 without spin), the floor's force on the body (world, 3), the body orientation (row-
#: major, 9), the contact point on the sole (body frame, 3), the body's angular velocity (body
#: frame, 3), the usable-surface margin (1), the contact point on the floor (x, y).
DY, FORCE, ROT, R1, WB, MARGIN, CONTACT = 0, 12, 15, 24, 27, 30, 31
ROWS = 33


@entry
def phase_terms(Y, PAR, SEMI, spin, WA, OUT):
    """Row ``i`` of ``OUT`` (``(n, ROWS)``): Theorem 1 at state ``Y[i]`` (``(n, 12)``; ``w2``
    ignored unless ``spin``) of the body ``PAR[i]`` (``(n, PAR_LEN)``,
    :func:`reduced_model.solvers.kernel_params.pack_model`) on the stance sole of semi-axes
    ``SEMI`` (3), with the applied wrench ``WA[i]`` (body frame, about the body origin: torque,
    then force)."""
    a0, a1, a2 = SEMI[0], SEMI[1], SEMI[2]
    for i in range(Y.shape[0]):
        y, par, w = Y[i], PAR[i], WA[i]
        w2 = y[11] if spin else 0.0
        o = theorem1_applied(
            y[0], y[1], y[2], y[3], y[9], y[10], w2, a0, a1, a2, par, spin,
            w[0], w[1], w[2], w[3], w[4], w[5],
        )  # fmt: skip
        out = OUT[i]
        for j in range(15):
            out[DY + j] = o[j]
        R = quat_matrix(y[0], y[1], y[2], y[3])
        for j in range(9):
            out[ROT + j] = R[j]
        c, F = foot_params(par)
        r = foot_point(-R[6], -R[7], -R[8], a0, a1, a2, c, F)
        out[R1], out[R1 + 1], out[R1 + 2] = r[0], r[1], r[2]
        out[WB] = R[0] * y[9] + R[3] * y[10] + R[6] * w2
        out[WB + 1] = R[1] * y[9] + R[4] * y[10] + R[7] * w2
        out[WB + 2] = R[2] * y[9] + R[5] * y[10] + R[8] * w2
        cx, cy, margin = contact_margin(y[0], y[1], y[2], y[3], y[4], y[5], a0, a1, a2, par)
        out[MARGIN], out[CONTACT], out[CONTACT + 1] = margin, cx, cy
    return OUT


@entry
def quat_matrices(Y, OUT):
    """``OUT[i]`` (``(n, 3, 3)``): the rotation matrix of the quaternion ``Y[i, :4]``
    (``(w, x, y, z)``, normalised first) of state ``Y[i]``."""
    for i in range(Y.shape[0]):
        R = quat_matrix(Y[i, 0], Y[i, 1], Y[i, 2], Y[i, 3])
        for j in range(3):
            for k in range(3):
                OUT[i, j, k] = R[3 * j + k]
    return OUT
