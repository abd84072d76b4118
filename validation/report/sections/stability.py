"""The stability section: the MuJoCo biped's and the paper's closed-loop reduced walker's stride
maps side by side (the stored ``stability`` study, read, never run here:
:func:`validation.experiments.stability.study.read_stored`): fixed-point residuals, Floquet
multipliers with the perturbation-size check, push basins per direction, and what they say about
the paper's implicit claim that the reduced model's walking is the robot's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ...experiments.stability.study import StoredStability
from ..figures.stability import MODEL_WORDS, stability_figure
from ..figures.style import save
from ..section import Section

__all__ = ["section", "stability_text", "model_numbers"]

TITLE = "Stability by return maps: MuJoCo's biped and the reduced walker"


def model_numbers(st: StoredStability, model: str) -> dict:
    """One model's numbers from the stored table: residuals, the chosen perturbation size and
    whether its check converged, the multipliers (moduli, largest first), the basin edges."""
    fp = st.rows(model, "fixed_point").set_index("name")["value"]
    eps = st.rows(model, "eps")
    chosen = eps[eps["status"] == "chosen"].iloc[0]
    fit = eps[eps["name"] == "fit"].iloc[0]
    mu = st.rows(model, "multiplier")
    one = st.rows(model, "multiplier_one_stride")
    settle = st.rows(model, "settle")["value"].to_numpy(float)
    b = st.rows(model, "basin").set_index("name")
    return {
        "residual": float(fp["residual"]),
        "settle_ratio": float(fp.get("settle_ratio", np.nan)),
        "settle_last": float(settle[-1]) if len(settle) else float("nan"),
        "stride_s": float(fp["stride_s"]),
        "mass_kg": float(fp["mass_kg"]),
        "eps": float(chosen["value"]),
        "converged": fit["status"] == "converged",
        "tol": float(fit["lo"]),
        "fit_residual": float(fit["value"]),
        "max_by_eps": {
            float(r["value"]): float(r["hi"]) for _, r in eps[eps["name"] == "eps"].iterrows()
        },
        "moduli": np.hypot(mu["value"], mu["im"]).to_numpy(float),
        "lead": complex(mu["value"].iloc[0], mu["im"].iloc[0]) if len(mu) else complex("nan"),
        "one_stride_max": float(np.hypot(one["value"], one["im"]).max()) if len(one) else np.nan,
        "basin": {d: (float(r["lo"]), float(r["hi"]), r["status"]) for d, r in b.iterrows()},
    }


def _lam(z: complex) -> str:
    return f"{z.real:.3f}" if abs(z.imag) < 5e-4 else f"{z.real:.3f} ± {abs(z.imag):.3f}i"


def _push(edge) -> str:
    lo, hi, status = edge
    if status == "survived_max":
        return f"≥ {lo:.2f}"
    if status == "fell_at_zero":
        return "none (fell unpushed)"
    return f"{lo:.2f}"


def stability_text(st: StoredStability) -> str:
    """The section's prose, every number and every verdict word read from the stored table."""
    if st.table is None:
        return (f"Not run: no fresh stored table of the stability study ({st.missing}). Run "
                "`testbed study stability`, then the report.")  # fmt: skip
    n = {m: model_numbers(st, m) for m in MODEL_WORDS}
    parts = []
    for m, (words, _) in MODEL_WORDS.items():
        x = n[m]
        by = ", ".join(f"{e:g}: {v:.3f}" for e, v in x["max_by_eps"].items())
        conv = ("converged" if x["converged"] else
                f"did not converge (no two sizes within {x['tol']:g}; the size of the smallest "
                f"change is used; max |λ| per size {by})")  # fmt: skip
        parts.append(
            f"**{words}**: stride {x['stride_s']:.3f} s, ||P(x*) − x*|| = {x['residual']:.2g} "
            f"(last settling stride {x['settle_last']:.2g}, settling decay per stride "
            f"{x['settle_ratio']:.2f}); perturbation size {x['eps']:g} "
            f"chosen, the check {conv}; leading multiplier {_lam(x['lead'])}, "
            f"max |λ| = {x['moduli'].max():.3f} (one-stride block alone "
            f"{x['one_stride_max']:.3f}; fit residual {x['fit_residual']:.2g}); pushes survived "
            "(m/s of CoM velocity at the strike): "
            + ", ".join(f"{d} {_push(e)}" for d, e in x["basin"].items())
        )
    mj, rd = n["mujoco"], n["reduced"]
    stable = {m: bool(n[m]["moduli"].max() < 1.0) for m in n}
    undecided = [m for m in n if not n[m]["converged"]]
    if undecided:
        verdict = (
            "Stability by multipliers is not decided: the perturbation-size check of the "
            + " and the ".join(MODEL_WORDS[m][0] for m in undecided)
            + " did not converge (max |λ| from "
            + "; ".join(
                f"{min(n[m]['max_by_eps'].values()):.2f} to "
                f"{max(n[m]['max_by_eps'].values()):.2f} over the sizes"
                for m in undecided
            )
            + "), so whether the reduced model agrees with MuJoCo about the gait's stability "
            "rests on the push basins below"
        )
        bad_fit = [m for m in undecided if n[m]["fit_residual"] > 0.1]
        if bad_fit:
            verdict += (
                ". The fitted map leaves "
                + ", ".join(f"{100 * n[m]['fit_residual']:.0f} %" for m in bad_fit)
                + " of the later strides' response unexplained ("
                + " and the ".join(MODEL_WORDS[m][0] for m in bad_fit)
                + "): the six section coordinates do not carry that map as a smooth function "
                "at these sizes"
            )
        rate = ""
    else:
        if stable["mujoco"] == stable["reduced"]:
            verdict = (f"Both stride maps are {'stable' if stable['mujoco'] else 'unstable'} "
                       "(max |λ| " + ("below" if stable["mujoco"] else "above") + " 1): on "
                       "this point the reduced model agrees with MuJoCo about whether the gait "
                       "is stable")  # fmt: skip
        else:
            s_m = "stable" if stable["mujoco"] else "unstable"
            s_r = "stable" if stable["reduced"] else "unstable"
            verdict = (f"The two disagree: MuJoCo's stride map is {s_m}, the reduced walker's "
                       f"{s_r}: a walk the reduced model predicts does not carry its stability "
                       "to the robot")  # fmt: skip
        ratio = rd["moduli"].max() / mj["moduli"].max()
        rate = (f"; the reduced walker's slowest mode decays {'faster' if ratio < 1 else 'slower'}"
                f" (max |λ| ratio reduced / MuJoCo {ratio:.2f})")  # fmt: skip
    fin = {m: n[m]["settle_ratio"] for m in n if np.isfinite(n[m]["settle_ratio"])}
    slow = [MODEL_WORDS[m][0] for m, r in fin.items()
            if r < 1.0 and n[m]["converged"] and r > n[m]["moduli"].max() + 0.05]  # fmt: skip
    if slow:
        rate += (
            ". The settling walk decays slower than the largest multiplier for the "
            + " and the ".join(slow)
            + ": a slower mode than the rigid velocity changes excite (a configuration "
            "the section holds, or the walk's own drift)"
        )
    wander = [MODEL_WORDS[m][0] for m, r in fin.items() if r >= 1.0]
    if wander:
        rate += (
            ". The settling residuals of the "
            + " and the ".join(wander)
            + " do not decay over the last strides: the walk wanders at the level of its "
            "residual rather than converging onto one fixed point"
        )
    dirs = [d for d in mj["basin"] if d in rd["basin"]]
    smaller = [d for d in dirs if rd["basin"][d][0] < mj["basin"][d][0]]
    larger = [d for d in dirs if rd["basin"][d][0] > mj["basin"][d][0]]
    basin = (
        "The reduced walker survives smaller pushes than MuJoCo's in "
        + (", ".join(smaller) if smaller else "no direction")
        + " and larger ones in "
        + (", ".join(larger) if larger else "no direction")
        + (
            ": its basin is the more pessimistic"
            if len(smaller) > len(larger)
            else ": its basin is the more optimistic"
            if len(larger) > len(smaller)
            else ": neither basin contains the other"
        )  # fmt: skip
    )
    weakest = {m: min(n[m]["basin"], key=lambda d: n[m]["basin"][d][0]) for m in n}
    weak = (f"The weakest direction is {weakest['mujoco']} for MuJoCo and "
            f"{weakest['reduced']} for the reduced walker"
            + (" (the same)" if weakest["mujoco"] == weakest["reduced"] else
               " (not the same: the reduced model misplaces the robot's weak side)"))  # fmt: skip
    return (
        "Poincaré section: the right heel strike (stride map, right to right), coordinates the "
        "CoM velocity and the centroidal angular velocity in the heading frame; perturbations "
        "are rigid velocity changes at the strike, multipliers are the eigenvalues of the stride "
        "map fitted by central differences over the strides after each perturbation, the size "
        "chosen by a convergence check; a push is a horizontal CoM velocity change at the strike "
        "(an impulse of the mass times it), survived if the walker walks the study's steps after "
        f"it (stored table `{st.path.name}`, commit "
        f"{str(st.meta.get('git_commit', 'unknown'))[:12]}).\n\n"
        + "\n\n".join(parts)
        + "\n\n"
        + verdict
        + rate
        + ". "
        + basin
        + ". "
        + weak
        + "."
    )


def _tables(st: StoredStability) -> list[tuple[str, pd.DataFrame]]:
    t = st.table
    mu = t[t["kind"].isin(["multiplier", "multiplier_one_stride"])].copy()
    mu["modulus"] = np.hypot(mu["value"], mu["im"])
    eps = t[t["kind"] == "eps"].rename(columns={"value": "eps_or_fit_residual",
                                                "lo": "change_or_tol", "hi": "max_modulus"})  # fmt: skip
    b = t[t["kind"] == "basin"].rename(columns={"name": "direction", "lo": "survived_m_s",
                                                "hi": "fell_m_s", "value": "impulse_N_s",
                                                "i": "evaluations"})  # fmt: skip
    fp = t[t["kind"].isin(["section", "fixed_point"])]
    return [
        ("Fixed points: x* per section coordinate and ||P(x*) − x*||", fp[["model", "kind", "name",
                                                                         "value", "unit"]]),
        ("Multipliers (the fitted stride map; and the one-stride block with the configuration "
         "held)", mu[["model", "kind", "i", "value", "im", "modulus"]]),
        ("Perturbation sizes tried: the multipliers' change from the previous size and their max "
         "modulus; fit: its residual and the tolerance",
         eps[["model", "name", "i", "eps_or_fit_residual", "change_or_tol", "max_modulus",
              "status"]]),
        ("Push basin slice per direction", b[["model", "direction", "survived_m_s", "fell_m_s",
                                              "impulse_N_s", "status", "evaluations"]]),
    ]  # fmt: skip


def section(st: StoredStability, fig_dir: Path | None) -> Section:
    sec = Section("stability", TITLE, stability_text(st))
    if st.table is None:
        return sec
    sec.tables += _tables(st)
    if fig_dir is not None:
        path = save(stability_figure(st.table), Path(fig_dir) / "stability.png")
        sec.figures.append(
            ("Left: Floquet multipliers of both models' stride maps in the unit circle. Right: "
             "the largest horizontal push (CoM velocity change at the strike) each survives per "
             "direction; error bars reach the smallest push that made it fall", path)
        )  # fmt: skip
    return sec
