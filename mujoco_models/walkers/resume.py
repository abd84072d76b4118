"""A MuJoCo walk that can be stopped at a heel strike, copied, perturbed and resumed
(:class:`ResumableWalk`): what a return map of the walk (strike to strike) needs.

The walk is :func:`mujoco_models.walkers.run.walk`'s loop without its records: the gait
controller (:class:`~.controller.GaitController`) from the walker's start state, the control law
every ``control_every`` MuJoCo steps, and the same fall checks (non-finite state, a new MuJoCo
warning, the pelvis below the walker's fall height, the torso tilted more than 0.6 rad, no heel
strike for ``max_step_s``). A snapshot (:meth:`ResumableWalk.snapshot`) is MuJoCo's whole
``MjData`` (``mj_copyData``: state, warm start, contacts, controls) and a deep copy of the
controller (its phase, locked angles, swing path, servo gains); :meth:`~ResumableWalk.restore`
puts both back and writes the snapshot's servo gains into the model again (the controller sets
them per phase). A walk resumed from a snapshot repeats the walk that went on from it, bit for
bit (``tests/mujoco_models/test_resume.py``).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .base import set_servo_gains
from .controller import GaitController
from .params import GaitParams
from .record import WalkStop

__all__ = ["Snapshot", "StrikeSection", "ResumableWalk", "centroidal_state"]


@dataclass(frozen=True)
class Snapshot:
    """A walk's whole state at one instant: MuJoCo's data, the controller, the step counter."""

    data: mujoco.MjData
    ctl: GaitController
    k: int


@dataclass(frozen=True)
class StrikeSection:
    """The walker's centroidal state at the instant its landing sole reaches the floor (world
    axes): time (s), CoM (m), CoM velocity (m/s), angular momentum about the CoM (N m s), the
    centroidal angular velocity ``w_c = I_c^-1 L_c`` (rad/s) and the pelvis's yaw (rad, the
    heading of its x axis)."""

    t: float
    c: np.ndarray
    v_c: np.ndarray
    L_c: np.ndarray
    w_c: np.ndarray
    yaw: float


def centroidal_state(sim, data) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(c, v_c, L_c, I_c)`` of the whole walker now, world axes: its CoM (m), CoM velocity
    (m/s), angular momentum about the CoM (N m s, MuJoCo's ``subtree_angmom`` of the root) and
    composite rotational inertia about the CoM (kg m^2, from every body's mass, inertia and pose:
    ``sum_i R_i J_i R_i^T + m_i (|r_i|^2 1 - r_i r_i^T)``, ``r_i`` from the CoM to body ``i``'s
    centre of mass). ``data``'s positions must be current (``mj_forward``: after ``mj_step`` with
    RK4 they are a stage's)."""
    m, b = sim.model, sim.base_id
    mujoco.mj_subtreeVel(m, data)
    c = data.subtree_com[b].copy()
    r = data.xipos[1:] - c
    R = data.ximat[1:].reshape(-1, 3, 3)
    J = np.einsum("nij,nj,nkj->ik", R, m.body_inertia[1:], R)
    mass = m.body_mass[1:]
    J += np.einsum("n,nij->ij", mass, np.einsum("nk,nk->n", r, r)[:, None, None] * np.eye(3)
                   - r[:, :, None] * r[:, None, :])  # fmt: skip
    return c, data.subtree_linvel[b].copy(), data.subtree_angmom[b].copy(), J


class ResumableWalk:
    """A walk of ``walker`` (a :class:`~.base.Walker`, design or robot name, as
    :func:`~.run.walk` takes) from its start on ``stance``, advanced strike by strike
    (:meth:`run_to_strike`). Between strikes nothing is recorded; :attr:`stop` is ``None`` while
    the walker walks, else the :class:`~.record.WalkStop` value of its fall.

    Raises:
        ValueError: an unknown walker or stance foot.
    """

    def __init__(self, walker="biped", params: GaitParams | None = None, *, stance: str = "right",
                 max_step_s: float = 1.5):  # fmt: skip
        from .run import make_walker

        self.walker = make_walker(walker)
        self.params = params or self.walker.params
        self.sim = self.walker.build()
        self.m = self.sim.model
        self.data = self.walker.start(self.sim, stance, self.params)
        self.ctl = GaitController(self.sim, self.walker, self.params, stance, self.data)
        self.control_every = self.walker.spec.control_every
        self.max_step_s = float(max_step_s)
        self.k = 0
        self.stop: str | None = None
        self._memo = {id(self.sim): self.sim, id(self.m): self.m, id(self.walker): self.walker}
        self.ctl.control(self.data, update=True)
        self._warn0 = np.array([w.number for w in self.data.warning])
        self._scratch = mujoco.MjData(self.m)
        self._floor = next(i for i in range(self.m.ngeom)
                           if self.m.geom_type[i] == mujoco.mjtGeom.mjGEOM_PLANE)  # fmt: skip
        self._prev: list[tuple[np.ndarray, np.ndarray, float]] = []  # the last states stepped from
        self.struck: str | None = None  # the foot of the last strike run_to_strike stopped at

    # --- snapshots ---------------------------------------------------------------------------

    def snapshot(self) -> Snapshot:
        """The walk's whole state now (module docstring)."""
        d = mujoco.MjData(self.m)
        mujoco.mj_copyData(d, self.m, self.data)
        return Snapshot(d, copy.deepcopy(self.ctl, dict(self._memo)), self.k)

    def restore(self, snap: Snapshot) -> None:
        """Put the walk back to ``snap`` (the snapshot stays usable)."""
        mujoco.mj_copyData(self.data, self.m, snap.data)
        self.ctl = copy.deepcopy(snap.ctl, dict(self._memo))
        set_servo_gains(self.m, self.ctl.acts.servo, self.ctl.kp, self.ctl.kv)
        self.k = snap.k
        self.stop = None
        self._prev = []
        self.struck = None

    # --- perturbations -----------------------------------------------------------------------

    def add_velocity(self, dv_com=(0.0, 0.0, 0.0), dw=(0.0, 0.0, 0.0)) -> None:
        """Change the walker's velocity now by a rigid motion of the whole body, joint rates kept:
        its CoM velocity by ``dv_com`` (m/s, world) and its angular velocity by ``dw`` (rad/s,
        world) about the CoM. The CoM velocity changes by exactly ``dv_com`` and the angular
        momentum about the CoM by ``I_c dw`` (:func:`centroidal_state`). An impulse ``J`` (N s) on
        the CoM is ``dv_com = J / M``."""
        dv, dw = np.asarray(dv_com, float), np.asarray(dw, float)
        if dv.shape != (3,) or dw.shape != (3,) or not (np.all(np.isfinite(dv))
                                                        and np.all(np.isfinite(dw))):  # fmt: skip
            raise ValueError(f"dv_com and dw must be finite 3-vectors, got {dv_com}, {dw}")
        d, b, a = self.data, self.sim.base_id, self.sim.free_dof_adr
        mujoco.mj_forward(self.m, d)
        R = d.xmat[b].reshape(3, 3)
        # free joint: linear velocity of its anchor (world), angular velocity (body axes)
        anchor = d.xanchor[int(self.m.body_jntadr[b])]
        d.qvel[a : a + 3] += dv - np.cross(dw, d.subtree_com[b] - anchor)
        d.qvel[a + 3 : a + 6] += R.T @ dw
        mujoco.mj_forward(self.m, d)

    # --- running -----------------------------------------------------------------------------

    def _fall(self) -> str | None:
        d, ctl = self.data, self.ctl
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return WalkStop.NON_FINITE
        if np.any(d.warning.number > self._warn0):
            return WalkStop.MUJOCO_WARNING
        b = self.sim.base_id
        if d.xpos[b][2] < ctl.min_pelvis_height:
            return WalkStop.PELVIS_LOW
        if math.acos(max(-1.0, min(1.0, d.xmat[b].reshape(3, 3)[2, 2]))) > 0.6:
            return WalkStop.TORSO_TILT
        if d.time - ctl.t_strike > self.max_step_s:
            return WalkStop.NO_HEEL_STRIKE
        return None

    def run_to_strike(self, side: str | None = None, n: int = 1) -> str | None:
        """Advance to the ``n``-th next heel strike (of foot ``side`` only, if given): the state is
        then the first MuJoCo state in which the landing sole touches the floor, the controls of
        that instant computed. Returns the foot that struck, or ``None`` after a fall
        (:attr:`stop` says which)."""
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        if self.stop is not None:
            return None
        m, d = self.m, self.data
        while True:
            self._prev = [*self._prev[-2:], (d.qpos.copy(), d.qvel.copy(), float(d.time))]
            mujoco.mj_step(m, d)
            self.k += 1
            self.stop = self._fall()
            if self.stop is not None:
                return None
            struck = self.ctl.control(d, update=self.k % self.control_every == 0)
            if struck is not None and (side is None or struck == side):
                n -= 1
                if n == 0:
                    self.struck = struck
                    return struck

    # --- the section ---------------------------------------------------------------------------

    def _at(self, q, v, t):
        d = self._scratch
        d.qpos[:], d.qvel[:], d.time = q, v, t
        mujoco.mj_forward(self.m, d)
        return d

    def strike_section(self) -> StrikeSection:
        """The centroidal state when the landing sole's gap to the floor (``mj_geomDistance``) was
        zero, at the strike :meth:`run_to_strike` stopped at: extrapolated linearly in time from
        the last two states before the step in which the contact appeared whose gap was still
        positive (the flow is smooth there; the state the strike is detected in has had contact
        force for part of a step, and sampling the strike at MuJoCo's time step alone leaves a
        jitter of one step's change of velocity in the section, a few mm/s).

        Raises:
            ValueError: not stopped at a strike, or too few states recorded before it."""
        if self.struck is None or len(self._prev) < 2:
            raise ValueError("strike_section needs a walk stopped at a strike by run_to_strike")
        g = self.ctl.foot_geom[self.struck]
        rows = []
        for q, v, t in self._prev:
            d = self._at(q, v, t)
            gap = mujoco.mj_geomDistance(self.m, d, g, self._floor, 0.05, None)
            c, vc, L, J = centroidal_state(self.sim, d)
            R = d.xmat[self.sim.base_id].reshape(3, 3)
            yaw = math.atan2(R[1, 0], R[0, 0])
            rows.append((gap, t, c, vc, L, np.linalg.solve(J, L), yaw))
        free = [r for r in rows if r[0] > 0.0]
        if len(free) < 2:
            free = rows[-2:]  # the sole was already touching: extrapolate from the last two
        (h0, *a), (h1, *b) = free[-2], free[-1]
        s = h1 / (h0 - h1) if h0 != h1 else 0.0  # beyond the last state, in units of its step
        a[-1] = b[-1] - math.remainder(b[-1] - a[-1], 2 * math.pi)  # yaw unwrapped
        x = [bb + s * (bb - aa) for aa, bb in zip(a, b, strict=True)]
        return StrikeSection(float(x[0]), *(np.asarray(v, float) for v in x[1:-1]), float(x[-1]))
