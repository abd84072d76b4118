"""The two stride maps compared: the parametric MuJoCo biped's (:class:`MujocoStrideMap`) and the
paper's closed-loop reduced walker's (:class:`ReducedStrideMap`), both on the same Poincaré
section and both perturbed the same way.

**Section.** The right foot's heel strike (the instant its sole reaches the floor, before the
impact), every second strike: the map is the stride map (right strike to right strike), so left
and right strikes are never compared. Its coordinates (:data:`SECTION`) are the centroidal
velocity state in the heading frame (axes: the pelvis's yaw at the strike, ``x`` forward, ``y``
left, ``z`` up): the CoM velocity ``v_c`` (m/s) and the centroidal angular velocity
``w_c = I_c^-1 L_c`` (rad/s, ``L_c`` the angular momentum about the CoM, ``I_c`` the composite
rotational inertia there: for the reduced walker its locked body's, for MuJoCo the bodies'
sum). Left out: the CoM's horizontal position and the heading, neutral by symmetry (a walk moved
or turned on the floor is the same walk: in world axes a heading that does not come back would
show as a velocity change that never decays), and the configuration at the strike (joint angles
and the body's tilt):
the strike condition (the sole on the floor) and the controller's locked stance leg set it, and
it is not perturbed. Its effect is measured instead of assumed: the map is also fitted over the
later strides (:mod:`.floquet`), where the configuration follows the perturbation, and the fit's
residual is reported.

**Perturbation.** At the fixed point's strike the whole walker's velocity is changed by a rigid
motion, joint rates and configuration kept: ``v_c += dv`` and ``w_c += dw``. MuJoCo: the free
joint's velocity (:meth:`mujoco_models.walkers.resume.ResumableWalk.add_velocity`), in the first
MuJoCo state in which the landing sole touches (one time step, 0.5 ms, after the section's
instant), then the walk resumed from a snapshot (``mj_copyData`` and a copy of the controller).
Reduced walker: its pre-strike momentum (the :class:`~reduced_model.walking.inputs.StrikeState`
its step starts from, Eq. 27 applied after). A push is such a change of ``v_c`` alone,
horizontal (an impulse ``M dv`` on the CoM), at the strike: the reduced walker's interface
starts at strikes, so MuJoCo is pushed there too (not at mid-stance).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mujoco_models.walkers.resume import ResumableWalk
from reduced_model.spatial import inverse_pose
from reduced_model.walking.inputs import StrikeState, WalkInputs
from reduced_model.walking.steps import CAUSAL_VARIANTS, run_walker

__all__ = ["SECTION", "DIRECTIONS", "MujocoStrideMap", "ReducedStrideMap", "strike_section"]

#: The section's coordinates: name -> unit.
SECTION = {"v_x": "m/s", "v_y": "m/s", "v_z": "m/s", "w_x": "rad/s", "w_y": "rad/s",
           "w_z": "rad/s"}  # fmt: skip

#: Push directions (horizontal unit vectors in the heading frame: +x forward, +y left).
DIRECTIONS = {"forward": (1.0, 0.0), "backward": (-1.0, 0.0), "left": (0.0, 1.0),
              "right": (0.0, -1.0)}  # fmt: skip

_D = len(SECTION)


def _rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _mujoco_x(walk) -> tuple[np.ndarray, float]:
    s = walk.strike_section()
    R = _rz(s.yaw)
    return np.r_[R.T @ s.v_c, R.T @ s.w_c], float(s.t)


def _residuals(xs: list[np.ndarray]) -> list[float]:
    return [float(np.linalg.norm(b - a)) for a, b in zip(xs, xs[1:], strict=False)]


class MujocoStrideMap:
    """The MuJoCo walker's stride map (module docstring): the walk settles ``settle_strides``
    strides from its start, its last right strike is ``x*`` (:attr:`x_star`); calling the map
    with perturbations ``dX`` (n, 6) resumes the walk from that strike perturbed, ``strides``
    strides each, and returns the sections reached (n, strides, 6), NaN after a fall."""

    name = "mujoco"

    def __init__(self, walker="biped", params=None, *, settle_strides: int = 12,
                 strides: int = 3, survive_steps: int = 8):  # fmt: skip
        self.walk = w = ResumableWalk(walker, params)
        self.strides, self.survive_steps = int(strides), int(survive_steps)
        xs, ts = [], []
        for _ in range(settle_strides + 1):
            if w.run_to_strike("right") is None:
                raise RuntimeError(f"the MuJoCo walk fell while settling: {w.stop}")
            x, t = _mujoco_x(w)
            xs.append(x)
            ts.append(t)
        self.settle = xs
        self.settle_residual = _residuals(xs)
        self.x_star = xs[-1]
        self.stride_s = float(ts[-1] - ts[-2])
        self.mass_kg = float(w.sim.total_mass)
        self.R_star = _rz(w.strike_section().yaw)
        self.snap = w.snapshot()
        self.mujoco_strides = 0  # strides simulated by the map and the pushes (cost)

    def _perturb(self, dv, dw) -> None:
        w = self.walk
        w.restore(self.snap)
        R = self.R_star
        w.add_velocity(R @ np.asarray(dv, float), R @ np.asarray(dw, float))

    def _run(self, dv, dw, strides: int) -> np.ndarray:
        w = self.walk
        self._perturb(dv, dw)
        out = np.full((strides, _D), np.nan)
        for k in range(strides):
            if w.run_to_strike("right") is None:
                break
            self.mujoco_strides += 1
            out[k] = _mujoco_x(w)[0]
        return out

    def __call__(self, dX: np.ndarray) -> np.ndarray:
        return np.stack([self._run(dx[:3], dx[3:], self.strides) for dx in np.asarray(dX, float)])

    def fixed_point_residual(self) -> float:
        """``||P(x*) - x*||``: the unperturbed walk's next right strike against ``x*``."""
        return float(np.linalg.norm(self._run(np.zeros(3), np.zeros(3), 1)[0] - self.x_star))

    def survives(self, dv: np.ndarray) -> np.ndarray:
        """For each horizontal CoM velocity change ``dv`` (n, 2) at the strike (NaN rows: not
        asked), whether the walker then walks ``survive_steps`` more steps without a fall."""
        out = []
        for d in np.asarray(dv, float):
            if not np.all(np.isfinite(d)):
                out.append(True)
                continue
            self._perturb((d[0], d[1], 0.0), (0.0, 0.0, 0.0))
            out.append(self.walk.run_to_strike(None, n=self.survive_steps) is not None)
        return np.array(out)


def strike_section(inp: WalkInputs, s: StrikeState) -> tuple[np.ndarray, dict]:
    """The section coordinates (``v_c``, ``w_c`` in the heading frame) of a reduced walker's
    strike state, and what perturbing it needs (CoM ``c``, momentum, ``I_c`` world, mass, the
    heading frame ``R_h``): the walker locked at ``s.q`` in the stance foot frame (Eq. 2), the
    momentum ``s.P_world`` about the world origin, the pelvis's pose from the foot's and the
    segment poses."""
    body = inp.model.locked_body(s.q, f"{s.stance}_foot")
    H = np.asarray(s.H_w_foot, float)
    R = H[:3, :3]
    c = R @ body.com + H[:3, 3]
    P = np.asarray(s.P_world, float)
    p = P[3:]
    L_c = P[:3] - np.cross(c, p)
    I_c = R @ body.J_com @ R.T
    R_pel = R @ inverse_pose(inp.model.segment_poses(s.q)[f"{s.stance}_foot"])[:3, :3]
    R_h = _rz(float(np.arctan2(R_pel[1, 0], R_pel[0, 0])))
    x = np.r_[R_h.T @ p / body.mass, R_h.T @ np.linalg.solve(I_c, L_c)]
    return x, {"c": c, "p": p, "L_c": L_c, "I_c": I_c, "mass": float(body.mass), "R_h": R_h}


def _perturbed(inp: WalkInputs, s: StrikeState, dv, dw) -> StrikeState:
    _, k = strike_section(inp, s)
    p = k["p"] + k["mass"] * (k["R_h"] @ np.asarray(dv, float))
    L_c = k["L_c"] + k["I_c"] @ (k["R_h"] @ np.asarray(dw, float))
    return dataclasses.replace(s, P_world=np.r_[L_c + np.cross(k["c"], p), p])


class ReducedStrideMap:
    """The closed-loop reduced walker's stride map (module docstring; :func:`run_walker` with the
    closed loop's variant, push-off left out, servo lag modelled, RK4 at ``dt``): started from
    right strike ``first`` of the walk ``inp`` (MuJoCo's state there, the only thing read from
    it), it settles ``settle_strides`` strides on its own; its last right strike is ``x*``."""

    name = "reduced"

    def __init__(self, inp: WalkInputs, first: int, *, settle_strides: int = 20,
                 strides: int = 3, survive_steps: int = 8, dt: float = 4e-3):  # fmt: skip
        s0 = inp.strike(first)
        if s0.stance != "right":
            raise ValueError(f"strike {first} is a {s0.stance} strike; the section is the right's")
        self.inp, self.dt = inp, float(dt)
        self.variant = CAUSAL_VARIANTS[1]
        self.strides, self.survive_steps = int(strides), int(survive_steps)
        (run,) = self._runs([s0], 2 * settle_strides + 1)
        strikes = self._strikes(run)
        if len(strikes) < 2 * settle_strides + 1:
            raise RuntimeError(f"the reduced walker fell while settling after "
                               f"{len(strikes) - 1} steps")  # fmt: skip
        rights = strikes[::2]
        xs = [strike_section(inp, s)[0] for s in rights]
        self.settle = xs
        self.settle_residual = _residuals(xs)
        self.x_star = xs[-1]
        self.strike_star = rights[-1]
        self.stride_s = float(rights[-1].t_strike - rights[-2].t_strike)
        self.mass_kg = strike_section(inp, s0)[1]["mass"]

    def _runs(self, strikes, n_steps):
        return run_walker(self.inp, strikes, n_steps, self.variant, dt=self.dt)

    @staticmethod
    def _strikes(run) -> list[StrikeState]:
        """The strike states a run reached (its start, then every switch's), up to a failure."""
        out = [run[0].start.strike]
        for sr in run:
            if sr.start.phase is None or not sr.record.struck or sr.switch is None:
                break
            if sr.switch.strike is None:
                break
            out.append(sr.switch.strike)
        return out

    @staticmethod
    def _walked(run, n_steps: int) -> bool:
        if len(run) < n_steps:
            return False
        for j, sr in enumerate(run):
            if sr.start.phase is None or not sr.record.struck:
                return False
            if j < n_steps - 1 and (sr.switch is None or sr.switch.strike is None):
                return False
        return True

    def __call__(self, dX: np.ndarray) -> np.ndarray:
        dX = np.asarray(dX, float)
        starts = [_perturbed(self.inp, self.strike_star, d[:3], d[3:]) for d in dX]
        runs = self._runs(starts, 2 * self.strides + 1)
        out = np.full((len(dX), self.strides, _D), np.nan)
        for i, run in enumerate(runs):
            rights = self._strikes(run)[2::2]
            for k, s in enumerate(rights[: self.strides]):
                out[i, k] = strike_section(self.inp, s)[0]
        return out

    def fixed_point_residual(self) -> float:
        """``||P(x*) - x*||``: the unperturbed reduced walker's next right strike against ``x*``."""
        return float(np.linalg.norm(self(np.zeros((1, _D)))[0, 0] - self.x_star))

    def survives(self, dv: np.ndarray) -> np.ndarray:
        """As :meth:`MujocoStrideMap.survives`, for the reduced walker (one batch)."""
        dv = np.asarray(dv, float)
        ask = [i for i in range(len(dv)) if np.all(np.isfinite(dv[i]))]
        out = np.ones(len(dv), bool)
        if not ask:
            return out
        starts = [_perturbed(self.inp, self.strike_star, (dv[i, 0], dv[i, 1], 0.0), (0, 0, 0))
                  for i in ask]  # fmt: skip
        for i, run in zip(ask, self._runs(starts, self.survive_steps), strict=True):
            out[i] = self._walked(run, self.survive_steps)
        return out
