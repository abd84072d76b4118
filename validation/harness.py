"""The case runner: one description, the reduced model and MuJoCo from the same initial state,
aligned in time, compared, and checked against the case's regression bounds.

Each case kind has a runner returning a :class:`~validation.report.section.Section` (metrics in
``summary['metrics']``, tables, figures, checks). :func:`run_case` dispatches on the kind.
"""

from __future__ import annotations

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from mujoco_models import state as mjs  # noqa: E402
from mujoco_models.profiles import get_profile  # noqa: E402
from mujoco_models.single_body import build_single_body  # noqa: E402
from reduced_model.body import RigidBody  # noqa: E402
from reduced_model.hybrid import simulate_hybrid  # noqa: E402
from reduced_model.rolling import initial_state, simulate_rolling  # noqa: E402
from reduced_model.spatial import homogeneous, quat_to_matrix, so3_exp  # noqa: E402

from . import impacts as imp  # noqa: E402
from .cases import ValidationCase  # noqa: E402
from .metrics import align_in_time, orientation_errors, trail_deviation  # noqa: E402
from .report.section import Check, Section  # noqa: E402

__all__ = ["run_case", "compare_roll", "RUNNERS"]


def _profile(case: ValidationCase):
    return get_profile(case.profile, **case.profile_overrides)


def _checks(case: ValidationCase, metrics: dict) -> list[Check]:
    out = []
    for b in case.bounds:
        if b.metric not in metrics:
            raise RuntimeError(f"case {case.name!r}: metric {b.metric!r} was not computed")
        out.append(Check(f"{case.name}: {b.metric}", float(metrics[b.metric]), b.bound, b.kind))
    return out


def _fig_path(fig_dir, name):
    if fig_dir is None:
        return None
    Path(fig_dir).mkdir(parents=True, exist_ok=True)
    return Path(fig_dir) / name


# ----------------------------------------------------------------------------------------------
# rolling comparisons (cases 1 and 2)
# ----------------------------------------------------------------------------------------------


def compare_roll(
    body: RigidBody,
    stance: str,
    y0,
    *,
    spin: str,
    duration: float,
    profile,
    rtol: float = 1e-11,
    sample_every_s: float = 1e-3,
):
    """Reduced model (Theorem 1) and MuJoCo from the same rolling state; returns
    (metrics, error table, reduced table, MuJoCo table)."""
    sim = build_single_body(body, stance, profile=profile)
    d = sim.make_data()
    mjs.set_state_from_rolling(sim, d, y0, stance, spin)
    every = max(1, int(round(sample_every_s / profile.timestep)))
    run = mjs.simulate(sim, d, duration, sample_every=every, require_contact=stance)
    if not run.completed:
        raise RuntimeError(f"MuJoCo roll stopped early: {run.message}")
    ref = simulate_rolling(
        body,
        stance,
        y0,
        spin=spin,
        duration=duration,
        sample_dt=every * profile.timestep,
        rtol=rtol,
        atol=rtol * 1e-2,
    )
    if ref.stop_reason != "duration":
        raise RuntimeError(f"reduced-model roll stopped early: {ref.message}")
    mt = run.table
    t = mt["t_s"].to_numpy()
    rt = ref.table
    cols = [
        "contact_floor_x_m",
        "contact_floor_y_m",
        "com_x_m",
        "com_y_m",
        "com_z_m",
        "w_x_rad_s",
        "w_y_rad_s",
        "w_z_rad_s",
        "q_w",
        "q_x",
        "q_y",
        "q_z",
        "energy_J",
    ]
    R_ = align_in_time(t, rt["t_s"].to_numpy(), rt[cols].to_numpy())
    red = pd.DataFrame(R_, columns=cols)
    red.insert(0, "t_s", t)
    trail_m = mt[[f"{stance}_contact_floor_x_m", f"{stance}_contact_floor_y_m"]].to_numpy()
    ok = np.all(np.isfinite(trail_m), axis=1)  # t = 0 may have no active contact yet
    trail_r = red[["contact_floor_x_m", "contact_floor_y_m"]].to_numpy()
    Rr = np.stack([quat_to_matrix(q) for q in red[["q_w", "q_x", "q_y", "q_z"]].to_numpy()])
    Rm = np.stack([quat_to_matrix(q) for q in mt[["q_w", "q_x", "q_y", "q_z"]].to_numpy()])
    ang = orientation_errors(Rr, Rm)
    com_e = np.linalg.norm(
        red[["com_x_m", "com_y_m", "com_z_m"]].to_numpy()
        - mt[["com_x_m", "com_y_m", "com_z_m"]].to_numpy(),
        axis=1,
    )
    w_e = np.linalg.norm(
        red[["w_x_rad_s", "w_y_rad_s", "w_z_rad_s"]].to_numpy()
        - mt[["w_x_rad_s", "w_y_rad_s", "w_z_rad_s"]].to_numpy(),
        axis=1,
    )
    trail_e = np.full(len(t), np.nan)
    trail_e[ok] = np.linalg.norm(trail_r[ok] - trail_m[ok], axis=1)
    E = mt["energy_J"].to_numpy()
    metrics = {
        **trail_deviation(trail_r[ok], trail_m[ok]),
        "orientation_max_mrad": 1e3 * float(ang.max()),
        "com_max_mm": 1e3 * float(com_e.max()),
        "angvel_max_rad_s": float(w_e.max()),
        "energy_drift_mujoco_mJ": 1e3 * float(np.abs(E - E[0]).max()),
        "slip_max_mm_s": 1e3 * float(np.nanmax(mt[f"{stance}_slip_speed_m_s"].to_numpy())),
        "penetration_max_um": 1e6 * float(np.nanmax(mt[f"{stance}_penetration_m"].to_numpy())),
        "reduced_energy_drift_rel": ref.summary()["energy_drift_rel"],
    }
    errors = pd.DataFrame(
        {
            "t_s": t,
            "orientation_err_mrad": 1e3 * ang,
            "com_err_mm": 1e3 * com_e,
            "angvel_err_rad_s": w_e,
            "trail_err_mm": 1e3 * trail_e,
            "energy_mujoco_J": E,
            "energy_reduced_J": red["energy_J"].to_numpy(),
        }
    )
    return metrics, errors, red, mt


def _fig_roll(errors, red, mt, stance, path, title):
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    ax = axs[0]
    ax.plot(
        red["contact_floor_x_m"],
        red["contact_floor_y_m"],
        "-",
        lw=2.5,
        color="#7fd3ff",
        label="reduced model (Theorem 1)",
    )
    ax.plot(
        mt[f"{stance}_contact_floor_x_m"],
        mt[f"{stance}_contact_floor_y_m"],
        "--",
        lw=1.2,
        color="k",
        label="MuJoCo",
    )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("contact trail on the floor", fontsize=9)
    ax = axs[1]
    ax.semilogy(errors["t_s"], errors["trail_err_mm"], label="trail [mm]")
    ax.semilogy(errors["t_s"], errors["orientation_err_mrad"], label="orientation [mrad]")
    ax.semilogy(errors["t_s"], errors["com_err_mm"], label="CoM [mm]")
    ax.semilogy(errors["t_s"], errors["angvel_err_rad_s"], label="angular velocity [rad/s]")
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("reduced vs MuJoCo, errors over time", fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _roll_section(case, body, stance, y0, spin, duration, fig_dir, *, text="", check=True):
    prof = _profile(case)
    metrics, errors, red, mt = compare_roll(
        body, stance, y0, spin=spin, duration=duration, profile=prof
    )
    sec = Section(case.name, case.description or case.name, text=text)
    sec.summary = {"kind": case.kind, "profile": prof.name, "metrics": metrics}
    sec.tables.append(("metrics", pd.DataFrame([metrics])))
    path = _fig_path(fig_dir, f"{case.name}_trail.png")
    if path is not None:
        _fig_roll(errors, red, mt, stance, path, f"{case.name}: profile {prof.name}, spin {spin}")
        sec.figures.append(("Contact trail, reduced vs MuJoCo, and errors over time", path))
    if check:
        sec.checks = _checks(case, metrics)
    sec.summary["final_contact_mujoco_m"] = (
        mt[[f"{stance}_contact_floor_x_m", f"{stance}_contact_floor_y_m"]].to_numpy()[-1].tolist()
    )
    return sec


def run_roll(case: ValidationCase, fig_dir=None, progress=None) -> Section:
    rc = case.rolling
    body, y0 = rc.body, rc.initial_state()
    if case.params["body_origin"] == "com":
        H = homogeneous(np.eye(3), -body.com)
        body = body.reframed(H)
        y0 = initial_state(
            body, rc.stance, rc.orientation, rc.angular_velocity, spin=rc.spin, contact=y0[7:9]
        )
    elif case.params["body_origin"] != "as_given":
        raise ValueError(
            f"case {case.name}: validation.body_origin must be 'as_given' or 'com', "
            f"got {case.params['body_origin']!r}"
        )
    return _roll_section(
        case,
        body,
        rc.stance,
        y0,
        rc.spin,
        rc.duration,
        fig_dir,
        text=f"Body: {rc.body_source}; stance foot `{rc.stance}`; spin `{rc.spin}`.",
    )


def run_section5(case: ValidationCase, fig_dir=None, progress=None) -> Section:
    from reduced_model import design

    kw = {
        k: v
        for k, v in (("robot", case.params["robot"]), ("posture", case.params["posture"]))
        if v is not None
    }
    if case.params["gamma_deg"] is not None:
        kw["gamma_deg"] = tuple(case.params["gamma_deg"])
    if case.params["beta_deg"] is not None:
        kw["beta_deg"] = case.params["beta_deg"]
    setup = design.default_setup(**kw)
    _, opt = design.solve_optimum(setup)
    width, speed = map(float, opt.x)
    body, y0 = design.design_point(setup, opt.x)
    sec = _roll_section(
        case,
        body,
        "right",
        y0,
        "no_spin",
        setup.t_step,
        fig_dir,
        text=(
            f"The Section V optimum (2r_y = {width:.6f} m, |w_init| = {speed:.6f} "
            f"rad/s, found by Newton from the sweep) rolled by the reduced model "
            f"(no spin) and by MuJoCo (torsional friction) for t_step = "
            f"{setup.t_step} s. Body: {setup.body_source}."
        ),
        check=False,
    )
    m = sec.summary["metrics"]
    m["d_reduced_m"] = float(opt.d)
    end_mj = np.asarray(sec.summary["final_contact_mujoco_m"])
    m["d_mujoco_mm"] = 1e3 * float(np.linalg.norm(end_mj - np.asarray(setup.target)))
    sec.summary.update({"width_m": width, "speed_rad_s": speed})
    sec.tables[0] = ("metrics", pd.DataFrame([m]))
    sec.checks = _checks(case, m)
    return sec


# ----------------------------------------------------------------------------------------------
# drops (case 3)
# ----------------------------------------------------------------------------------------------


def _profile_restitution(prof) -> float:
    from mujoco_models.calibration import measure_drop

    return float(measure_drop(prof)["drop_restitution"])


def _drop_states(rng, n, body, foot, tilt_deg_max, down, lat_max, ang_max, gap):
    out = []
    for _ in range(n):
        axis = rng.normal(size=3)
        axis[2] *= 0.3
        R = so3_exp(axis / np.linalg.norm(axis) * np.radians(rng.uniform(0, tilt_deg_max)))
        H = homogeneous(R, np.zeros(3))
        H[2, 3] = -float(body.foot(foot).lowest_height(H)) + gap
        v = np.array([*rng.uniform(-lat_max, lat_max, 2), -rng.uniform(*down)])
        w = rng.uniform(-ang_max, ang_max, 3)
        out.append((H, np.concatenate([R.T @ w, R.T @ v])))
    return out


def _run_drops(sim, states, *, restitution, feet=None, settle_taus=5.0):
    """Drop each state; record until the first impact's post window has passed."""
    tau = sim.profile.contact_time_constant
    rows = []
    for k, (H, T, q) in enumerate(states):
        d = sim.make_data()
        mjs.set_state(sim, d, H, T, q)
        first = {}

        def stop(t, data, first=first):
            if data.ncon and "t" not in first:
                first["t"] = t
            if "t" in first and t > first["t"] + settle_taus * tau:
                return "after_impact"
            return None

        rec = imp.record(sim, d, 0.2, stop=stop)
        hits = imp.find_impacts(rec, feet=feet)
        if not hits:
            raise RuntimeError(f"drop {k}: no impact within 0.2 s ({rec.stop_reason})")
        foot, i, j = hits[0]
        r = imp.measure_impact(rec, foot, i, j, restitution=restitution, index=k).row
        rows.append(r)
    return pd.DataFrame(rows)


def _impact_metrics(df: pd.DataFrame) -> dict:
    return {
        "impacts": float(len(df)),
        "loss_rel_err_eq27_max": float(df["rel_err_eq27"].abs().max()),
        "loss_rel_err_eq27_mean": float(df["rel_err_eq27"].abs().mean()),
        "loss_rel_err_eq17_max": float(df["rel_err_eq17"].abs().max()),
        "eq26_vs_eq27_max": float(df["eq26_vs_eq27_twist"].max()),
        "twist_err_rel_max": float((df["twist_err_eq27"] / df["twist_norm_after"]).max()),
    }


def _fig_losses(df, path, title, *, eq17=True):
    fig, ax = plt.subplots(figsize=(7, 4.2))
    x = np.arange(len(df))
    ax.bar(x - 0.27, df["energy_lost_measured_J"], 0.27, label="measured in MuJoCo")
    ax.bar(x, df["energy_lost_eq27_J"], 0.27, label="Eq. 27, locked inertia")
    if eq17:
        ax.bar(x + 0.27, df["energy_lost_eq17_J"], 0.27, label="Eq. 17, full M, joints free")
    ax.set_xlabel("impact")
    ax.set_ylabel("energy lost [J]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_drops(case: ValidationCase, fig_dir=None, progress=None) -> Section:
    from reduced_model import design

    p = case.params
    setup = design.default_setup()
    width = p["width_m"]
    if width is None:
        width = float(design.solve_optimum(setup)[1].x[0])
    body = setup.rigid_body(width)
    prof = _profile(case)
    e = _profile_restitution(prof)
    sim = build_single_body(body, "right", profile=prof)
    rng = np.random.default_rng(p["seed"])
    states = [
        (H, T, None)
        for H, T in _drop_states(
            rng,
            p["count"],
            body,
            "right",
            p["tilt_deg_max"],
            p["down_speed_range"],
            p["lateral_speed_max"],
            p["angular_speed_max"],
            1e-3 * p["gap_mm"],
        )
    ]
    df = _run_drops(sim, states, restitution=e)
    metrics = _impact_metrics(df)
    sec = Section(
        case.name,
        case.description or case.name,
        text=(
            f"{len(df)} drops of the Section V body (foot width {width:.4f} m) onto its "
            f"foot; MuJoCo profile `{prof.name}` (effective restitution {e:.3f} on the "
            f"standard drop). Predictions from MuJoCo's pre-impact state: Eq. 27 on "
            f"the locked inertia, plastic and with that restitution; for a single body "
            f"Eq. 17 on the full mass matrix coincides with Eq. 27."
        ),
    )
    sec.summary = {"kind": case.kind, "profile": prof.name, "restitution": e, "metrics": metrics}
    sec.tables += [("metrics", pd.DataFrame([metrics])), ("per-impact energies", df)]
    path = _fig_path(fig_dir, f"{case.name}_losses.png")
    if path is not None:
        _fig_losses(df, path, f"{case.name}: energy lost per drop", eq17=False)
        sec.figures.append(("Energy lost per drop: measured vs Eq. 27", path))
    sec.checks = _checks(case, metrics)
    return sec


# ----------------------------------------------------------------------------------------------
# locked biped (case 4) and rocking (case 5)
# ----------------------------------------------------------------------------------------------


def _biped(case):
    from reduced_model.biped import parametric_biped

    p = case.params
    kw = dict(total_mass=p["total_mass"], leg_mass_fraction=p["leg_mass_fraction"])
    if p.get("foot_semi_axes") is not None:
        kw["foot_semi_axes"] = tuple(p["foot_semi_axes"])
    return parametric_biped(**kw)


def _tilted_start(body: RigidBody, tilt: float, stance: str):
    """Pose tilted by ``tilt`` about x, the stance foot on the floor (1 um pressed in, so that
    MuJoCo's contact exists at t = 0 in every model)."""
    H = homogeneous(so3_exp(np.array([tilt, 0.0, 0.0])), np.zeros(3))
    H[2, 3] = -float(body.foot(stance).lowest_height(H)) - 1e-6
    return H


def _reduced_from_pose(body, stance, H, w_world, spin="free"):
    R = H[:3, :3]
    r1 = body.foot(stance).contact_point(R)
    p = H[:3, 3].copy()
    p[2] = -(R[2] @ r1)  # exactly on the rigid floor
    return initial_state(body, stance, R, w_world, spin=spin, position=p)


def run_locked_biped(case: ValidationCase, fig_dir=None, progress=None) -> Section:
    from mujoco_models.biped import build_biped

    p = case.params
    desc = _biped(case)
    prof = _profile(case)
    weld = build_biped(desc, q=p["posture"], joints="weld", profile=prof)
    body = weld.reduced
    single = build_single_body(body, "right", profile=prof)
    stance = "right"
    H = _tilted_start(body, p["tilt_rad"], stance)
    recs = {}
    for label, sim in (("welded biped", weld), ("single body", single)):
        d = sim.make_data()
        mjs.set_state(sim, d, H, np.zeros(6))
        recs[label] = imp.record(sim, d, p["duration"])
    tw = recs["welded biped"].samples(every=2)
    ts = recs["single body"].samples(every=2)
    n = min(len(tw), len(ts))
    dpos = np.linalg.norm(
        tw[["p_x_m", "p_y_m", "p_z_m"]].to_numpy()[:n]
        - ts[["p_x_m", "p_y_m", "p_z_m"]].to_numpy()[:n],
        axis=1,
    )
    Rw = np.stack([quat_to_matrix(q) for q in tw[["q_w", "q_x", "q_y", "q_z"]].to_numpy()[:n]])
    Rs = np.stack([quat_to_matrix(q) for q in ts[["q_w", "q_x", "q_y", "q_z"]].to_numpy()[:n]])
    drot = orientation_errors(Rw, Rs)
    # reduced model: roll on the right foot, strike the left (Eq. 27), roll on
    y0 = _reduced_from_pose(body, stance, H, np.zeros(3))
    hy = simulate_hybrid(
        body,
        stance,
        y0,
        duration=p["duration"],
        max_impacts=5,
        sample_dt=2 * prof.timestep,
        rtol=1e-11,
        atol=1e-13,
    )
    rec = recs["welded biped"]
    hits = imp.find_impacts(rec)
    hits = [h for h in hits if h[0] != stance or rec.t[h[1]] > 0.01]
    mj_imp = [imp.measure_impact(rec, f, i, j, index=k) for k, (f, i, j) in enumerate(hits)]
    metrics = {
        "weld_vs_single_pos_mm": 1e3 * float(dpos.max()),
        "weld_vs_single_rot_mrad": 1e3 * float(drot.max()),
        "impacts": float(len(mj_imp)),
    }
    # reduced vs MuJoCo until the first strike
    ph0 = hy.phases[0].table
    t_strike_red = hy.impacts[0].t if hy.impacts else np.nan
    t_strike_mj = rec.t[hits[0][1]] if hits else np.nan
    tm = tw["t_s"].to_numpy()
    sel = tm <= min(t_strike_red, t_strike_mj) - 2 * prof.contact_time_constant
    red = align_in_time(
        tm[sel], ph0["t_s"].to_numpy(), ph0[["contact_floor_x_m", "contact_floor_y_m"]].to_numpy()
    )
    mtr = tw[["right_contact_floor_x_m", "right_contact_floor_y_m"]].to_numpy()[sel]
    ok = np.all(np.isfinite(mtr), axis=1)
    metrics["reduced_trail_max_mm"] = 1e3 * float(np.linalg.norm(red[ok] - mtr[ok], axis=1).max())
    metrics["strike_time_err_ms"] = 1e3 * abs(t_strike_red - t_strike_mj)
    if hy.impacts and mj_imp:
        T_red = hy.impacts[0].T_plus
        T_mj = mj_imp[0].T_plus_measured
        metrics["post_impact_twist_rel_err"] = float(
            np.linalg.norm(T_red - T_mj) / np.linalg.norm(T_mj)
        )
    else:
        metrics["post_impact_twist_rel_err"] = float("nan")
    sec = Section(
        case.name,
        case.description or case.name,
        text=(
            "A biped with every joint welded (MuJoCo removes the joints: exact locking) "
            "against a single MuJoCo body with the same locked inertia (Eq. 2), and the "
            "reduced hybrid model (rolling, Eq. 27 at the strike), from the same tilted "
            f"start; profile `{prof.name}`."
        ),
    )
    sec.summary = {"kind": case.kind, "profile": prof.name, "metrics": metrics}
    sec.tables.append(("metrics", pd.DataFrame([metrics])))
    path = _fig_path(fig_dir, f"{case.name}.png")
    if path is not None:
        fig, axs = plt.subplots(1, 2, figsize=(11, 3.8))
        axs[0].semilogy(tw["t_s"][:n], 1e3 * np.maximum(dpos, 1e-16), label="position [mm]")
        axs[0].semilogy(tw["t_s"][:n], 1e3 * np.maximum(drot, 1e-16), label="orientation [mrad]")
        axs[0].set_title("welded biped vs single body (MuJoCo)", fontsize=9)
        axs[0].set_xlabel("t [s]")
        axs[0].legend(fontsize=8)
        axs[0].grid(alpha=0.3, which="both")
        ht = hy.table
        axs[1].plot(ht["t_s"], ht["w_x_rad_s"], lw=2.5, color="#7fd3ff", label="reduced (hybrid)")
        axs[1].plot(tw["t_s"], tw["w_x_rad_s"], "k--", lw=1, label="MuJoCo welded biped")
        axs[1].set_title("roll rate w_x through the strike", fontsize=9)
        axs[1].set_xlabel("t [s]")
        axs[1].set_ylabel("rad/s")
        axs[1].legend(fontsize=8)
        axs[1].grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        sec.figures.append(
            ("Locked biped vs single body, and the reduced model through the strike", path)
        )
    sec.checks = _checks(case, metrics)
    return sec


def run_rocking(case: ValidationCase, fig_dir=None, progress=None) -> Section:
    from mujoco_models.biped import build_biped

    p = case.params
    desc = _biped(case)
    prof = _profile(case)
    weld = build_biped(desc, q=p["posture"], joints="weld", profile=prof)
    body = weld.reduced
    stance = "right"
    H = _tilted_start(body, p["tilt_rad"], stance)
    w0 = np.array([p["roll_rate"], 0.0, 0.0])
    d = weld.make_data()
    mjs.set_state(weld, d, H, np.concatenate([H[:3, :3].T @ w0, np.zeros(3)]))
    rec = imp.record(weld, d, p["duration"])
    hits = [h for h in imp.find_impacts(rec) if rec.t[h[1]] > 0.005]
    mj = pd.DataFrame(
        [imp.measure_impact(rec, f, i, j, index=k).row for k, (f, i, j) in enumerate(hits)]
    )
    dd = weld.make_data()
    e_after = []
    for _, _, j in hits:
        rec.restore(dd, j)
        e_after.append(mjs.kinetic_energy(weld, dd) + mjs.potential_energy(weld, dd))
    mj["energy_after_measured_J"] = e_after
    y0 = _reduced_from_pose(body, stance, H, w0)
    hy = simulate_hybrid(
        body,
        stance,
        y0,
        duration=p["duration"],
        max_impacts=200,
        sample_dt=0.002,
        rtol=1e-11,
        atol=1e-13,
    )
    red = hy.impact_table()
    n = min(len(red), len(mj))
    # The reduced energy lives on a rigid floor; MuJoCo's potential is penetration-corrected.
    E0_mj = mj["potential_before_J"].iloc[0] + mj["kinetic_before_J"].iloc[0] if len(mj) else np.nan
    E0_red = red["kinetic_before_J"].iloc[0] + red["potential_J"].iloc[0] if len(red) else np.nan
    table = pd.DataFrame(
        {
            "impact": np.arange(n),
            "foot": mj["foot"].to_numpy()[:n],
            "t_measured_s": mj["t_pre_s"].to_numpy()[:n],
            "t_reduced_s": red["t_s"].to_numpy()[:n],
            "energy_lost_measured_J": mj["energy_lost_measured_J"].to_numpy()[:n],
            "energy_lost_eq27_J": mj["energy_lost_eq27_J"].to_numpy()[:n],
            "energy_lost_reduced_J": red["energy_lost_J"].to_numpy()[:n],
            "energy_after_measured_J": mj["energy_after_measured_J"].to_numpy()[:n],
            "energy_after_reduced_J": red["energy_after_J"].to_numpy()[:n],
        }
    )
    table["rel_err_eq27"] = mj["rel_err_eq27"].to_numpy()[:n]
    # The two floors differ (rigid vs soft), so compare the energy dissipated since the start.
    dissipated_mj = E0_mj - table["energy_after_measured_J"]
    table["dissipated_rel_err"] = (
        (E0_red - table["energy_after_reduced_J"]) - dissipated_mj
    ) / dissipated_mj
    metrics = {
        "impacts": float(len(mj)),
        "reduced_impacts": float(len(red)),
        "energy_after_rel_err_max": float(table["dissipated_rel_err"].abs().max()) if n else np.nan,
        "loss_rel_err_eq27_max": float(table["rel_err_eq27"].abs().max()) if n else np.nan,
        "impact_time_err_max_ms": 1e3
        * float((table["t_reduced_s"] - table["t_measured_s"]).abs().max())
        if n
        else np.nan,
    }
    sec = Section(
        case.name,
        case.description or case.name,
        text=(
            "A welded biped rocking from foot to foot on its two ellipsoidal feet. "
            "MuJoCo against the reduced hybrid simulation (rolling by Theorem 1, impact by "
            "Eq. 27, foot switch) started from the same state. 'dissipated' is the energy "
            "lost since the start, after each impact."
        ),
    )
    sec.summary = {
        "kind": case.kind,
        "profile": prof.name,
        "metrics": metrics,
        "reduced_stop_reason": hy.stop_reason,
    }
    sec.tables += [
        ("metrics", pd.DataFrame([metrics])),
        ("energy across impacts", table),
        ("per-impact energies (MuJoCo pre-impact state)", mj),
    ]
    path = _fig_path(fig_dir, f"{case.name}_energy.png")
    if path is not None:
        fig, axs = plt.subplots(1, 2, figsize=(11, 4))
        axs[0].plot(
            table["impact"], E0_mj - table["energy_after_measured_J"], "ko-", ms=4, label="MuJoCo"
        )
        axs[0].plot(
            table["impact"],
            E0_red - table["energy_after_reduced_J"],
            "s--",
            color="tab:blue",
            ms=4,
            label="reduced hybrid model",
        )
        axs[0].set_xlabel("impact")
        axs[0].set_ylabel("energy dissipated since the start [J]")
        axs[0].legend(fontsize=8)
        axs[0].grid(alpha=0.3)
        ht = hy.table
        tab = rec.samples(every=20)
        axs[1].plot(tab["t_s"], tab["w_x_rad_s"], "k-", lw=1, label="MuJoCo")
        axs[1].plot(ht["t_s"], ht["w_x_rad_s"], "--", color="tab:blue", lw=1.2, label="reduced")
        axs[1].set_xlabel("t [s]")
        axs[1].set_ylabel("roll rate w_x [rad/s]")
        axs[1].legend(fontsize=8)
        axs[1].grid(alpha=0.3)
        fig.suptitle(f"{case.name}: energy across impacts", fontsize=10)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        sec.figures.append(
            ("Energy dissipated across impacts and roll rate, reduced vs MuJoCo", path)
        )
    sec.checks = _checks(case, metrics)
    return sec


# ----------------------------------------------------------------------------------------------
# humanoid drop (case 6)
# ----------------------------------------------------------------------------------------------


def run_humanoid_drop(case: ValidationCase, fig_dir=None, progress=None) -> Section:
    from mujoco_models.humanoid import build_humanoid
    from mujoco_models.joints import JointDrive
    from reduced_model.robots import load_robot

    p = case.params
    prof = _profile(case)
    rob = load_robot(p["robot"])
    q_pin = rob.posture(p["posture"])
    model = rob.model
    qmap = {model.names[j]: float(q_pin[model.joints[j].idx_q]) for j in range(2, model.njoints)}
    sims = {
        "weld": build_humanoid(p["robot"], q=qmap, joints="weld", profile=prof),
        "position": build_humanoid(
            p["robot"],
            q=qmap,
            joints="position",
            profile=prof,
            drive=JointDrive(kp=p["kp"], kv=p["kv"]),
        ),
    }
    rng = np.random.default_rng(p["seed"])
    sim0 = sims["weld"]
    d0 = sim0.make_data()
    H_stand, _ = mjs.base_state(sim0, d0)
    drops = []
    for _ in range(p["count"]):
        # tilt towards the right foot so that it strikes first
        roll = np.radians(rng.uniform(1.0, p["tilt_deg_max"]))
        pitch = np.radians(rng.uniform(-p["tilt_deg_max"], p["tilt_deg_max"]) / 2)
        R = so3_exp([roll, 0, 0]) @ so3_exp([0, pitch, 0]) @ H_stand[:3, :3]
        H = homogeneous(R, H_stand[:3, 3])
        d = sim0.make_data()
        mjs.set_state(sim0, d, H, np.zeros(6))
        low = min(mjs.floor_distance(sim0, d, f)[0] for f in sim0.feet)
        H[2, 3] += -low + 1e-3 * p["gap_mm"]
        v = np.array([*rng.uniform(-0.1, 0.1, 2), -rng.uniform(*p["down_speed_range"])])
        w = rng.uniform(-0.3, 0.3, 3)
        drops.append((H, np.concatenate([R.T @ w, R.T @ v]), None))
    frames = []
    for mode, sim in sims.items():
        df = _run_drops(sim, drops, restitution=None)
        df.insert(1, "joints", mode)
        frames.append(df)
    df = pd.concat(frames, ignore_index=True)
    weld, servo = df[df["joints"] == "weld"], df[df["joints"] == "position"]
    lo = np.minimum(servo["energy_lost_eq27_J"], servo["energy_lost_eq17_J"])
    hi = np.maximum(servo["energy_lost_eq27_J"], servo["energy_lost_eq17_J"])
    between = (servo["energy_lost_measured_J"] >= lo) & (servo["energy_lost_measured_J"] <= hi)
    metrics = {
        "impacts": float(len(df)),
        "loss_rel_err_eq27_max": float(weld["rel_err_eq27"].abs().max()),
        "loss_rel_err_eq17_max": float(servo["rel_err_eq17"].abs().max()),
        "eq26_vs_eq27_max": float(servo["eq26_vs_eq27_twist"].max()),
        "measured_between_fraction": float(between.mean()),
    }
    sec = Section(
        case.name,
        case.description or case.name,
        text=(
            f"{p['robot']} ({p['posture']}) with ellipsoidal soles dropped onto its right "
            f"foot {p['count']} times, twice: with every joint welded (exactly locked, "
            "hypothesis 2 holds) and with the joints held by position servos (kp "
            f"{p['kp']:g} N m/rad, kv {p['kv']:g} N m s/rad). Eq. 27 assumes the joints "
            "locked through the impact (Eq. 26); Eq. 17 on the full mass matrix with the "
            "contact rows only assumes them free. Eq. 26 vs Eq. 27 is checked on MuJoCo's "
            "own mass matrix of the servo model."
        ),
    )
    sec.summary = {"kind": case.kind, "profile": prof.name, "metrics": metrics}
    sec.tables += [("metrics", pd.DataFrame([metrics])), ("per-impact energies", df)]
    path = _fig_path(fig_dir, f"{case.name}_losses.png")
    if path is not None:
        fig, axs = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
        for ax, (mode, sub) in zip(
            axs, (("welded joints", weld), ("servo-held joints", servo)), strict=True
        ):
            x = np.arange(len(sub))
            ax.bar(x - 0.27, sub["energy_lost_measured_J"], 0.27, label="measured in MuJoCo")
            ax.bar(x, sub["energy_lost_eq27_J"], 0.27, label="Eq. 27, locked inertia")
            ax.bar(x + 0.27, sub["energy_lost_eq17_J"], 0.27, label="Eq. 17, joints free")
            ax.set_title(mode, fontsize=9)
            ax.set_xlabel("drop")
            ax.grid(alpha=0.3, axis="y")
        axs[0].set_ylabel("energy lost [J]")
        axs[0].legend(fontsize=8)
        fig.suptitle(f"{case.name}: energy lost per impact", fontsize=10)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        sec.figures.append(("Energy lost per impact, welded and servo-held joints", path))
    sec.checks = _checks(case, metrics)
    return sec


RUNNERS = {
    "roll": run_roll,
    "section5_optimum": run_section5,
    "drops": run_drops,
    "locked_biped": run_locked_biped,
    "rocking": run_rocking,
    "humanoid_drop": run_humanoid_drop,
}


def run_case(case: ValidationCase, fig_dir=None, progress=None) -> Section:
    t0 = time.perf_counter()
    sec = RUNNERS[case.kind](case, fig_dir=fig_dir, progress=progress)
    sec.wall_s = time.perf_counter() - t0
    sec.summary["wall_s"] = sec.wall_s
    return sec
