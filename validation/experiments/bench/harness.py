"""What the validation harness costs beside MuJoCo itself, printed in one run.

``python -m validation.experiments.bench.harness [--long] [--repeats N]`` measures, in this process:

1. MuJoCo's side of a roll comparison (:func:`mujoco_models.state.simulate` with the case's
   sampling and contact check) against the bare ``mj_step`` loop over the same steps from the same
   state (nothing read, nothing checked), and against the per-step Python loop the harness ran
   before (:func:`mujoco_models.state.simulate_stepwise`); the ratios ``harness / mj_step`` are the
   numbers to compare between machines. Cases: ``heel_to_toe`` (0.6 s, RK4 at 0.5 ms, samples
   every 1 ms) and, with ``--long``, the 15 s rocking roll of
   ``tests/validation/experiments/test_validation.py``
   (samples every 10 ms);
2. the discrete Fréchet distance of two time-aligned trails: the compiled kernel against the numpy
   table it replaced (:func:`validation.experiments.measure.frechet.frechet_table`);
3. start-up: ``import validation.experiments.kinds`` and ``testbed roll heel_to_toe`` in fresh interpreters,
   with whether matplotlib or MuJoCo were imported;
4. the reduced walker's steps (:func:`reduced_model.walking.steps.run_walker`: the controller's
   swing law, push-off and switch on the reduced state) from heel strikes of the parametric biped,
   with Theorem 1 compiled (:mod:`reduced_model.solvers.compiled_steps`) against the numpy
   formulation, and the largest difference of their step times and end states.

Times are CPU seconds of this process (``time.process_time``: what other load on a shared machine
disturbs least) and wall seconds, medians over ``--repeats`` runs taken in alternation, so that
load from other processes hits every variant alike; the load average is printed before and after.
"""

from __future__ import annotations

import argparse
import copy
import os
import subprocess
import sys
import time

import mujoco
import numpy as np
import pandas as pd

__all__ = ["roll_overhead", "frechet_speed", "startup", "walking_steps", "main"]


def _median_times(fns: dict, repeats: int) -> dict:
    """name -> (median CPU s, median wall s), the variants run in alternation."""
    cpu = {k: [] for k in fns}
    wall = {k: [] for k in fns}
    for _ in range(repeats):
        for k, f in fns.items():
            c, w = time.process_time(), time.perf_counter()
            f()
            cpu[k].append(time.process_time() - c)
            wall[k].append(time.perf_counter() - w)
    return {k: (float(np.median(cpu[k])), float(np.median(wall[k]))) for k in fns}


def _long_rock_data(data: dict) -> dict:
    """The 15 s rocking roll of
    ``tests/validation/experiments/test_validation.py::test_a_15_s_validation_roll_passes``."""
    d = copy.deepcopy(data)
    d["name"] = "long_rock"
    d["body"].update(com=[0.0, 0.0, 0.45], inertia=[[1.6, 0, 0], [0, 1.45, 0], [0, 0, 0.35]])
    d["feet"]["right"].update(semi_axes=[0.3, 0.3, 0.05], center=[0.0, 0.0, 0.05])
    d["initial"].update(orientation=[0.9961947, 0.0, -0.0871557, 0.0], angular_velocity=[0, 0.3, 0])
    d["run"].update(duration=15.0, sample_dt=0.01)
    return d


def _roll_setup(data: dict):
    """``(sim, start(d), duration, sample stride, stance)`` of a roll case's MuJoCo side, as
    :func:`validation.experiments.measure.roll_compare.compare_roll` builds it."""
    from mujoco_models import state as mjs
    from mujoco_models.profiles import get_profile
    from mujoco_models.single_body import build_single_body
    from validation.experiments.cases import parse_validation_case
    from validation.experiments.measure.roll_compare import RollSettings, sample_stride

    case = parse_validation_case(data, f"{data['name']}.toml")
    rc = case.rolling
    prof = get_profile(case.profile, **case.profile_overrides)
    sim = build_single_body(rc.body, rc.stance, profile=prof)
    every = sample_stride(RollSettings.of_case(rc), prof.timestep)
    y0 = rc.initial_state()

    def start(d):
        mjs.set_state_from_rolling(sim, d, y0, rc.stance, rc.spin)

    return sim, start, rc.duration, every, rc.stance


def roll_overhead(long: bool = False, repeats: int = 5) -> pd.DataFrame:
    """Table 1 of the module docstring: one row per roll and variant."""
    from mujoco_models import state as mjs
    from reduced_model.case import load_toml
    from validation.experiments.cases import resolve_case_path

    base = load_toml(resolve_case_path("heel_to_toe"))
    cases = {"heel_to_toe": base}
    if long:
        cases["long_rock_15s"] = _long_rock_data(base)
    rows = []
    for name, data in cases.items():
        sim, start, duration, every, stance = _roll_setup(data)
        m = sim.model
        n = int(round(duration / m.opt.timestep))
        d = sim.make_data()
        sim.contact_probe()  # compiled once per model: not part of a run

        def bare(d=d, m=m, n=n, start=start):
            start(d)
            for _ in range(n):
                mujoco.mj_step(m, d)

        def harness(d=d, sim=sim, start=start, duration=duration, every=every, stance=stance):
            start(d)
            mjs.simulate(sim, d, duration, sample_every=every, require_contact=stance)

        def stepwise(d=d, sim=sim, start=start, duration=duration, every=every, stance=stance):
            start(d)
            mjs.simulate_stepwise(sim, d, duration, sample_every=every, require_contact=stance)

        fns = {"mj_step loop": bare, "harness (rollout)": harness}
        fns["per-step Python loop (before)"] = stepwise
        reps = repeats if n <= 5000 else max(1, repeats // 2)
        t = _median_times(fns, reps)
        ref_cpu, ref_wall = t["mj_step loop"]
        for k, (c, w) in t.items():
            rows.append(
                {
                    "roll": name,
                    "steps": n,
                    "samples": n // every + 1,
                    "integrator": mujoco.mjtIntegrator(m.opt.integrator).name,
                    "variant": k,
                    "cpu_s": c,
                    "wall_s": w,
                    "cpu_ratio": c / ref_cpu,
                    "wall_ratio": w / ref_wall,
                    "repeats": reps,
                }
            )
    return pd.DataFrame(rows)


def frechet_speed(sizes=(601, 3000), repeats: int = 5) -> pd.DataFrame:
    """Table 2: two time-aligned trails of ``n`` samples 20 um apart (the harness's case)."""
    from validation.experiments.measure.frechet import frechet_table
    from validation.experiments.measure.metrics import discrete_frechet

    rng = np.random.default_rng(0)
    rows = []
    for n in sizes:
        t = np.linspace(0.0, 1.0, n)
        P = np.column_stack([0.1 * t, 0.02 * np.sin(3 * t)])
        Q = P + rng.normal(scale=2e-5, size=P.shape)
        a, b = discrete_frechet(P, Q), frechet_table(P, Q)
        reps = repeats if n <= 1000 else 1
        times = _median_times(
            {"compiled": lambda P=P, Q=Q: discrete_frechet(P, Q),
             "numpy table": lambda P=P, Q=Q: frechet_table(P, Q)},
            reps,
        )  # fmt: skip
        rows.append(
            {
                "n": n,
                "compiled_cpu_s": times["compiled"][0],
                "numpy_table_cpu_s": times["numpy table"][0],
                "speedup_cpu": times["numpy table"][0] / times["compiled"][0],
                "identical": a == b,
            }
        )
    return pd.DataFrame(rows)


def startup(repeats: int = 5) -> pd.DataFrame:
    """Table 3: fresh interpreters (wall s, median), and what they imported."""
    probe = "\nimport sys; print('matplotlib' in sys.modules, 'mujoco' in sys.modules)"
    codes = {
        "import validation.experiments.kinds": "import validation.experiments.kinds",
        "testbed roll heel_to_toe": (
            "import contextlib, io\nfrom validation.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n    main(['roll', 'heel_to_toe'])"
        ),
    }
    rows = []
    for name, code in codes.items():
        walls, flags = [], None
        for _ in range(repeats):
            t = time.perf_counter()
            out = subprocess.run(
                [sys.executable, "-c", code + probe], check=True, capture_output=True, text=True
            )
            walls.append(time.perf_counter() - t)
            flags = out.stdout.split()[-2:]
        rows.append(
            {
                "what": name,
                "wall_s": float(np.median(walls)),
                "matplotlib": flags[0] == "True",
                "mujoco": flags[1] == "True",
            }
        )
    return pd.DataFrame(rows)


def _biped_strikes(n: int):
    """``n`` heel strikes of the parametric biped at its default posture, alternating stance
    feet, rolling forward at different speeds (the walker's inputs without a MuJoCo walk)."""
    from mujoco_models.walkers.params import GaitParams
    from reduced_model.biped import parametric_biped
    from reduced_model.walking.inputs import BipedLegs, StrikeState, WalkInputs, momentum_to_world

    desc = parametric_biped()
    q = {j: 0.0 for j in desc.joint_names}
    strikes = []
    for i in range(n):
        stance = ("right", "left")[i % 2]
        body = desc.locked_body(q, f"{stance}_foot")
        H = np.eye(4)
        H[:2, 3] = [0.3 * i, -0.1 if stance == "right" else 0.1]
        H[2, 3] = -float(body.foot(stance).lowest_height(np.eye(4)))
        T = np.array([0.1, 0.7 + 0.05 * i, 0.05, 0.35 + 0.02 * i, 0.05, -0.3])
        strikes.append(StrikeState(i, stance, 0.4 * i, dict(q), H,
                                   momentum_to_world(body.inertia @ T, H)))  # fmt: skip
    legs = BipedLegs(desc.thigh_length, desc.shank_length)
    return WalkInputs(desc, legs, GaitParams(), "no_spin", {s.index: s for s in strikes}), strikes


def walking_steps(n_strikes: int = 6, n_steps: int = 2, repeats: int = 5) -> pd.DataFrame:
    """Table 4: ``n_steps`` steps of the reduced walker from each of ``n_strikes`` strikes (one
    batch per step), on the numpy and the compiled formulation of Theorem 1 (RK4 at 4 ms, the
    walking comparisons' step)."""
    from reduced_model.walking.steps import CAUSAL_VARIANTS, run_walker

    inp, strikes = _biped_strikes(n_strikes)
    variant = CAUSAL_VARIANTS[0]

    def run(method):
        return run_walker(inp, strikes, n_steps, variant, dt=4e-3, method=method)

    a, b = run("numpy"), run("compiled")
    steps = [(x.record, y.record) for ra, rb in zip(a, b, strict=True)
             for x, y in zip(ra, rb, strict=True) if x.record.struck]  # fmt: skip
    times = _median_times({m: lambda m=m: run(m) for m in ("numpy", "compiled")}, repeats)
    return pd.DataFrame([{
        "steps": len(steps),
        "numpy_cpu_s": times["numpy"][0],
        "compiled_cpu_s": times["compiled"][0],
        "speedup_cpu": times["numpy"][0] / times["compiled"][0],
        "max_step_time_diff_s": max(abs(x.t_step - y.t_step) for x, y in steps),
        "max_end_state_diff": max(float(np.abs(x.y_end - y.y_end).max()) for x, y in steps),
    }])  # fmt: skip


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m validation.experiments.bench.harness", description=__doc__)
    ap.add_argument("--long", action="store_true", help="also the 15 s roll (~1 min more)")
    ap.add_argument("--repeats", type=int, default=5, help="runs per variant (median)")
    args = ap.parse_args(argv)
    pd.set_option("display.width", 160)
    pd.set_option("display.max_columns", 20)
    print(f"load average before: {os.getloadavg()}, cores: {os.cpu_count()}")
    print("\n1. MuJoCo's side of a roll comparison against the bare mj_step loop\n")
    print(roll_overhead(args.long, args.repeats).to_string(index=False, float_format="%.4g"))
    print("\n2. discrete Frechet distance of two time-aligned trails\n")
    print(frechet_speed(repeats=args.repeats).to_string(index=False, float_format="%.4g"))
    print("\n3. start-up in a fresh interpreter\n")
    print(startup(args.repeats).to_string(index=False, float_format="%.3g"))
    print("\n4. the reduced walker's steps: Theorem 1 compiled against numpy\n")
    print(walking_steps(repeats=args.repeats).to_string(index=False, float_format="%.4g"))
    print(f"\nload average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
