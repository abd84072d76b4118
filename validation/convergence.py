"""Convergence study: how the reduced-vs-MuJoCo discrepancy shrinks as MuJoCo's contact time
constant ``tau`` (``solref[0]``) and time step ``dt`` shrink.

Series (all on the ``near_rigid`` profile, changing only ``tau``, ``dt`` and, in series C, the
damping ratio):

* A: ``tau = 2 dt`` (the stiffest contact MuJoCo accepts) with ``dt`` halved each point;
* B: ``dt`` fixed at the smallest value of A, ``tau`` shrinking;
* C: the stiffest point of A with damping ratios 1, 2, 4 (restitution does not shrink with
  ``tau``: at damping ratio 1 it stays ~0.16, so the plastic-impact discrepancy needs damping).

Metrics: the contact-trail deviation of the standard heel-to-toe roll (max over the roll, mm) and,
over a set of drops of the Section V body, the mean relative error of Eq. 27's energy loss and of
its post-impact twist.
"""

from __future__ import annotations

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from mujoco_models.profiles import get_profile  # noqa: E402
from mujoco_models.single_body import build_single_body  # noqa: E402

from . import harness  # noqa: E402
from .cases import load_validation_case  # noqa: E402
from .report.section import Check, Section  # noqa: E402

__all__ = ["convergence_table", "convergence_section", "SERIES"]

DTS = (2e-3, 1e-3, 5e-4, 2.5e-4)
SERIES = (
    [("A: tau = 2 dt", dt, 2 * dt, 1.0) for dt in DTS]
    + [("B: dt = 0.25 ms", DTS[-1], tau, 1.0) for tau in (8e-3, 4e-3, 2e-3, 1e-3)]
    + [("C: damping", DTS[-1], 2 * DTS[-1], z) for z in (2.0, 4.0)]
)


def _drop_states(n_drops: int, seed: int = 11):
    from reduced_model import design

    setup = design.default_setup()
    body = setup.rigid_body(0.274)
    rng = np.random.default_rng(seed)
    states = harness._drop_states(rng, n_drops, body, "right", 10.0, (0.3, 0.9), 0.15, 0.8, 1e-3)
    return body, [(H, T, None) for H, T in states]


def convergence_table(*, n_drops: int = 8, progress=None) -> pd.DataFrame:
    say = progress or (lambda m: None)
    roll_case = load_validation_case("heel_to_toe").rolling
    body_d, drops = _drop_states(n_drops)
    rows = []
    for series, dt, tau, zeta in SERIES:
        say(f"convergence: {series}, dt {dt * 1e3:g} ms, tau {tau * 1e3:g} ms, damping {zeta:g}")
        prof = get_profile("near_rigid", timestep=dt, time_constant=tau, damping_ratio=zeta)
        t0 = time.perf_counter()
        m, *_ = harness.compare_roll(
            roll_case.body,
            roll_case.stance,
            roll_case.initial_state(),
            spin=roll_case.spin,
            duration=roll_case.duration,
            profile=prof,
            sample_every_s=max(dt, 1e-3),
        )
        sim = build_single_body(body_d, "right", profile=prof)
        df = harness._run_drops(sim, drops, restitution=None)
        rows.append(
            {
                "series": series,
                "timestep_ms": 1e3 * dt,
                "time_constant_ms": 1e3 * tau,
                "damping_ratio": zeta,
                "trail_max_mm": m["trail_max_mm"],
                "orientation_max_mrad": m["orientation_max_mrad"],
                "loss_rel_err_mean": float(df["rel_err_eq27"].abs().mean()),
                "loss_rel_err_max": float(df["rel_err_eq27"].abs().max()),
                "twist_rel_err_mean": float((df["twist_err_eq27"] / df["twist_norm_after"]).mean()),
                "wall_s": time.perf_counter() - t0,
            }
        )
    return pd.DataFrame(rows)


def convergence_section(fig_dir: Path | None, *, progress=None) -> Section:
    t0 = time.perf_counter()
    tab = convergence_table(progress=progress)
    sec = Section(
        "convergence",
        "Convergence study: MuJoCo's contact time constant and time step",
        text=__doc__.split("\n\n", 1)[1],
    )
    sec.tables.append(("discrepancy per setting", tab))
    a = tab[tab["series"].str.startswith("A")]
    b = tab[tab["series"].str.startswith("B")]
    c = tab[tab["series"].str.startswith("C")]
    # The discrepancy must shrink along series A (the trail) from the coarsest to the finest point.
    sec.checks = [
        Check(
            "convergence: trail error shrinks along A (finest/coarsest)",
            a["trail_max_mm"].iloc[-1] / a["trail_max_mm"].iloc[0],
            0.5,
        ),
        Check(
            "convergence: impact-loss error at the finest A point",
            a["loss_rel_err_mean"].iloc[-1],
            0.03,
        ),
    ]
    sec.summary = {"rows": tab.to_dict(orient="records")}
    if fig_dir is not None:
        Path(fig_dir).mkdir(parents=True, exist_ok=True)
        path = Path(fig_dir) / "convergence.png"
        fig, axs = plt.subplots(1, 3, figsize=(14, 4))
        axs[0].loglog(a["time_constant_ms"], a["trail_max_mm"], "o-", label="A: tau = 2 dt")
        axs[0].loglog(b["time_constant_ms"], b["trail_max_mm"], "s--", label="B: dt = 0.25 ms")
        axs[0].set_ylabel("trail deviation, max [mm]")
        axs[1].loglog(a["time_constant_ms"], a["loss_rel_err_mean"], "o-", label="A: tau = 2 dt")
        axs[1].loglog(b["time_constant_ms"], b["loss_rel_err_mean"], "s--", label="B: dt = 0.25 ms")
        axs[1].set_ylabel("impact energy loss, mean |rel. error| of Eq. 27")
        axs[2].loglog(a["time_constant_ms"], a["twist_rel_err_mean"], "o-", label="A: tau = 2 dt")
        axs[2].loglog(
            b["time_constant_ms"], b["twist_rel_err_mean"], "s--", label="B: dt = 0.25 ms"
        )
        for zeta, row in zip(c["damping_ratio"], c.itertuples(), strict=True):
            axs[1].plot(
                row.time_constant_ms,
                row.loss_rel_err_mean,
                "^",
                ms=8,
                label=f"C: damping ratio {zeta:g}",
            )
            axs[2].plot(
                row.time_constant_ms,
                row.twist_rel_err_mean,
                "^",
                ms=8,
                label=f"C: damping ratio {zeta:g}",
            )
        axs[2].set_ylabel("post-impact twist, mean rel. error")
        for ax in axs:
            ax.set_xlabel("contact time constant tau [ms]")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
        fig.suptitle("reduced model vs MuJoCo as the contact stiffens", fontsize=10)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        sec.figures.append(("Discrepancy vs contact time constant and time step", path))
    sec.wall_s = time.perf_counter() - t0
    return sec
