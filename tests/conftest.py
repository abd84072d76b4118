"""Test-session settings: offscreen rendering through EGL unless the caller chose another GL
backend (MuJoCo reads MUJOCO_GL when it first creates a rendering context), and the groups that
``make test`` keeps on one pytest-xdist worker (``-n 2 --dist loadgroup``).

A module-scoped fixture is computed once per worker that runs a test using it, so the modules
whose fixtures are expensive (a walk, a compiled sweep, a cluster) run on one worker: each is one
group named after it. The modules that start processes or servers of their own (Dask
LocalClusters of 2 worker processes, an external scheduler, a browser) share a group, so that two
of them never compete for the 2 cores at once; their servers listen on ports the OS picks. The
browser test also writes ``build/screenshot_first_screen.png`` (untracked); no other test touches it. Every
other test writes into its own ``tmp_path``.

The parametric biped's default walk of a given length is walked once per worker
(:func:`default_biped_walk`); the modules that use the same length share a group so that it is
walked once in all.
"""

import copy
import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

#: test module -> xdist group (see the module docstring)
XDIST_GROUPS = {
    # one walk (or walks) per configuration, shared by the module's tests
    "test_walking": "walk_biped",
    "test_walking_prediction": "walk_biped_prediction",
    "test_models": "walk_biped_prediction",  # the same 14-step default_biped_walk
    "test_humanoid_walk": "walk_humanoids",
    # module fixtures: the benchmark's tiny grid, compiled models and sweeps
    "test_bench": "test_bench",
    "test_mujoco_biped": "test_mujoco_biped",
    "test_mujoco_profiles": "test_mujoco_profiles",
    "test_contact_force": "test_contact_force",
    "test_impact_ledger_readings": "test_impact_ledger_readings",
    "test_design": "test_design",
    "test_claim_boundaries": "test_claim_boundaries",
    "test_hypotheses": "test_hypotheses",
    "test_arena_section": "test_arena_section",
    "test_arena": "test_arena",
    "test_error_budget_section": "test_error_budget_section",
    "test_walk_command": "test_walk_command",
    # processes and servers of their own
    "test_studies": "processes",
    "test_boundary": "processes",
    "test_sensitivity": "processes",
    "test_report_browser": "processes",
}


@pytest.fixture(scope="session")
def default_biped_walk():
    """``default_biped_walk(steps)``: ``walk(WalkerDesign(), GaitParams(), steps=steps)``, walked
    once per worker and length. Each call returns its own deep copy of the run, so a module that
    edits its run cannot change another's; only the MuJoCo spec (``run.sim.spec``, which cannot
    be copied, and which no test edits) is shared."""
    walks = {}

    def get(steps: int):
        if steps not in walks:
            from mujoco_models.walkers.biped import WalkerDesign
            from mujoco_models.walkers.params import GaitParams
            from mujoco_models.walkers.run import walk

            walks[steps] = walk(WalkerDesign(), GaitParams(), steps=steps)
        run = walks[steps]
        return copy.deepcopy(run, {id(run.sim.spec): run.sim.spec})

    return get


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """Mark the tests of :data:`XDIST_GROUPS`' modules with their ``xdist_group`` (before
    pytest-xdist reads the marks)."""
    for item in items:
        group = XDIST_GROUPS.get(item.module.__name__.rsplit(".", 1)[-1])
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))


#: module -> names of its registries (dicts) that a test may add to: a robot description file
#: registered by one test must not be seen by the next on the same worker
REGISTRIES = {
    "reduced_model.robots.catalog": ("ROBOTS", "ROBOT_SOLES"),
    "mujoco_models.walkers.robots": ("ROBOTS",),
}


@pytest.fixture(autouse=True)
def _registries_restored():
    """Each registry of :data:`REGISTRIES` whose module is imported is restored after the test to
    its content before it (entries a test registered are removed)."""
    import sys

    saved = {
        (mod, name): dict(getattr(sys.modules[mod], name))
        for mod, names in REGISTRIES.items()
        if mod in sys.modules
        for name in names
    }
    yield
    for mod, names in REGISTRIES.items():
        if mod not in sys.modules:
            continue
        for name in names:
            registry = getattr(sys.modules[mod], name)
            before = saved.get((mod, name))
            if before is None:  # imported during the test: keep what the import registered
                continue
            registry.clear()
            registry.update(before)
