"""The kernels' compile cache (:mod:`reduced_model.solvers.kernel_cache`): keyed on content,
never stale, verified, used only in a directory the user owns, and never a traceback.

Every scenario runs in fresh subprocesses (a cache is what one process leaves for the next) on a
copy of the kernel tree with a small probe kernel added, so that each cold compile costs seconds,
not the whole fixed-step kernel. The scenarios about what a cache is keyed on (a clone elsewhere,
an edited term of Theorem 1) use a probe through the real ``rhs_block`` (~6 s a cold compile);
those about where a cache may be read or written (read-only, unwritable home, truncated entry,
untrusted directories) use a light probe (a cross product through ``rolling.py``'s inline
``cross``, so the probe still depends on another file of the tree), which compiles in ~1 s.
"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from reduced_model.solvers import kernel_cache as cache

TREE = cache.project_kernels()[0]

#: The probe: an entry kernel of the copied tree that evaluates Theorem 1 for a block of states.
PROBE = """
from .jit import entry
from .rolling import rhs_block


@entry
def probe(X, S, par, spin, nl, D):
    rhs_block(X, S, par, spin, nl, D)
    return D
"""

#: The light probe: the same signature, the cross product of X's and S's first three rows (lane
#: by lane) through ``rolling.py``'s inline ``cross``.
LIGHT_PROBE = """
from .jit import entry
from .rolling import cross


@entry
def probe(X, S, par, spin, nl, D):
    for i in range(nl):
        D[i], D[nl + i], D[2 * nl + i] = cross(
            X[i], X[nl + i], X[2 * nl + i], S[i], S[nl + i], S[2 * nl + i]
        )
    return D
"""

#: The driver run in each subprocess: evaluate the probe, report results, cache hits, state.
DRIVER = """
import importlib, json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
pkg = importlib.import_module(sys.argv[2])
probe = importlib.import_module(sys.argv[2] + ".probe").probe
from reduced_model.solvers.compiled import demo_case, pack_model
body, foot, y = demo_case("free")
L = 32
X = np.zeros(12 * L); S = np.empty(3 * L); D = np.zeros(15 * L)
for r in range(12):
    X[r * L : (r + 1) * L] = y[r] * (1.0 + 0.01 * np.arange(L))
for c in range(3):
    S[c * L : (c + 1) * L] = foot.semi_axes[c]
out = probe(X, S, pack_model(body, foot), True, L, D)
from reduced_model.solvers.kernel_cache import cache_state
state = cache_state(str(pkg.TREE), sys.argv[2])
st = probe.stats
print(json.dumps({
    "out": out.tolist(),
    "hits": sum(st.cache_hits.values()),
    "misses": sum(st.cache_misses.values()),
    "state": state.describe(),
    "path": str(state.path),
}))
"""

#: A term of Theorem 1's right-hand side (the gyroscopic torque ``w_b x (I T)_ang``), dropped in
#: the edited copy.
TERM = "za0, za1, za2 = tg0 - IU[0] - c0 - k0, tg1 - IU[1] - c1 - k1, tg2 - IU[2] - c2 - k2"
DROPPED = "za0, za1, za2 = tg0 - IU[0] - k0, tg1 - IU[1] - k1, tg2 - IU[2] - k2"


def _tree(root: Path, name: str, *, edit: bool = False, probe: str = PROBE) -> tuple[Path, str]:
    """A copy of the kernel tree as package ``name`` under ``root`` (with ``probe``)."""
    dst = root / name
    shutil.copytree(TREE, dst, ignore=shutil.ignore_patterns("__pycache__"))
    (dst / "probe.py").write_text(probe)
    if edit:
        src = (dst / "rolling.py").read_text()
        assert src.count(TERM) == 1
        (dst / "rolling.py").write_text(src.replace(TERM, DROPPED))
    return root, name


def _run(tree, env_extra: dict, *, unprivileged=False):
    """Run the driver on ``tree`` in a fresh process; ``(result, warning lines, stderr)``."""
    env = {k: v for k, v in os.environ.items() if k not in (cache.ENV, "XDG_CACHE_HOME")}
    env.update(env_extra)
    env["PYTHONPATH"] = os.pathsep.join([str(Path(__file__).resolve().parents[2]), *sys.path])
    p = subprocess.run(
        [sys.executable, "-c", DRIVER, str(tree[0]), tree[1]],
        env=env, capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "Traceback" not in p.stderr, p.stderr
    warn = [ln for ln in p.stderr.splitlines() if "KernelCacheWarning" in ln]
    return json.loads(p.stdout.splitlines()[-1]), warn, p.stderr


def _populate(tmp_path_factory, probe: str):
    """A cache filled by one process from the copy ``k_orig`` with ``probe``; its first (cold)
    result."""
    base = tmp_path_factory.mktemp("kc")
    (base / "src_a").mkdir()
    tree = _tree(base / "src_a", "k_orig", probe=probe)
    root = base / "cache"
    res, warn, _ = _run(tree, {cache.ENV: str(root)})
    assert res["misses"] == 1 and res["hits"] == 0 and not warn
    return base, tree, root, res


@pytest.fixture(scope="module")
def populated(tmp_path_factory):
    """The cache of the probe through Theorem 1's ``rhs_block`` (:data:`PROBE`)."""
    return _populate(tmp_path_factory, PROBE)


@pytest.fixture(scope="module")
def populated_light(tmp_path_factory):
    """The cache of the light probe (:data:`LIGHT_PROBE`)."""
    return _populate(tmp_path_factory, LIGHT_PROBE)


def _copy_cache(populated, dst: Path) -> Path:
    shutil.copytree(populated[2], dst, symlinks=True)
    return dst


def _key_dir(populated, root: Path) -> Path:
    """The directory of ``populated``'s entries in its cache's copy at ``root``."""
    return Path(populated[3]["path"].replace(str(populated[2]), str(root)))


def test_key_is_the_content_not_the_path(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "c").mkdir()
    a, b = _tree(tmp_path / "a", "k"), _tree(tmp_path / "b", "k")
    c = _tree(tmp_path / "c", "k", edit=True)
    key = lambda t: cache.tree_key(str(t[0] / t[1]), t[1])  # noqa: E731
    assert key(a) == key(b)
    assert key(c) != key(a)
    assert cache.tree_key(str(a[0] / "k"), "other.package") != key(a)


def test_a_clone_elsewhere_loads_the_cache(populated, tmp_path):
    """The same sources at another path (a second clone, an install) load every kernel."""
    (tmp_path / "src").mkdir()
    tree = _tree(tmp_path / "src", populated[1][1])
    res, warn, _ = _run(tree, {cache.ENV: str(_copy_cache(populated, tmp_path / "c"))})
    assert res["hits"] == 1 and res["misses"] == 0 and not warn
    assert res["out"] == populated[3]["out"]


def test_an_edited_kernel_is_never_served_from_the_old_cache(populated, tmp_path):
    """A copy of the tree with one term of Theorem 1 dropped, in ``rolling.py`` (a file the
    probe's own file only imports), loaded from its own path with the populated cache: it is
    compiled, and its result differs; with the original tree the cache gives the original one."""
    (tmp_path / "src").mkdir()
    edited = _tree(tmp_path / "src", "k_orig", edit=True)
    root = _copy_cache(populated, tmp_path / "c")
    res, warn, _ = _run(edited, {cache.ENV: str(root)})
    assert res["misses"] == 1 and res["hits"] == 0 and not warn
    assert res["path"] != populated[3]["path"]
    out, ref = np.array(res["out"]), np.array(populated[3]["out"])
    assert np.abs(out - ref).max() > 1e-6  # the gyroscopic torque is gone
    # compiled in memory (no cache at all): the same numbers as the edited tree from its cache
    fresh, _, _ = _run(edited, {cache.ENV: "off"})
    assert fresh["out"] == res["out"] and fresh["misses"] == 1
    again, _, _ = _run(populated[1], {cache.ENV: str(root)})
    assert again["hits"] == 1 and again["out"] == populated[3]["out"]


def test_read_only_cache_is_loaded_and_misses_compile_in_memory(populated_light, tmp_path):
    root = _copy_cache(populated_light, tmp_path / "c")
    key_dir = _key_dir(populated_light, root)
    key_dir.chmod(0o500)
    try:
        res, warn, _ = _run(populated_light[1], {cache.ENV: str(root)})
        assert res["hits"] == 1 and res["out"] == populated_light[3]["out"]
        assert len(warn) == 1 and "read-only" in warn[0], warn
        # an empty read-only root: nothing to load, compiled in memory, one warning line
        empty = tmp_path / "empty"
        empty.mkdir(mode=0o500)
        res, warn, _ = _run(populated_light[1], {cache.ENV: str(empty)})
        assert res["misses"] == 1 and res["out"] == populated_light[3]["out"]
        assert len(warn) == 1 and "compiled in memory" in warn[0], warn
        assert res["state"].startswith("in memory only")
        assert list(empty.iterdir()) == []
    finally:
        key_dir.chmod(0o700)


def test_unwritable_home_compiles_in_memory(populated_light, tmp_path):
    home = tmp_path / "home"
    home.mkdir(mode=0o500)
    res, warn, _ = _run(populated_light[1], {"HOME": str(home)})
    assert res["misses"] == 1 and res["out"] == populated_light[3]["out"]
    assert len(warn) == 1 and str(home) in warn[0] and "compiled in memory" in warn[0], warn
    assert list(home.iterdir()) == []
    # a home below a file: the same
    (tmp_path / "afile").write_text("")
    res, warn, _ = _run(populated_light[1], {"HOME": str(tmp_path / "afile" / "x")})
    assert res["misses"] == 1 and len(warn) == 1 and "compiled in memory" in warn[0], warn


def test_a_truncated_entry_is_rebuilt(populated_light, tmp_path):
    root = _copy_cache(populated_light, tmp_path / "c")
    (data,) = _key_dir(populated_light, root).glob("*.nbc")
    blob = data.read_bytes()
    data.write_bytes(blob[: len(blob) // 2])
    res, warn, _ = _run(populated_light[1], {cache.ENV: str(root)})
    assert res["misses"] == 1 and res["out"] == populated_light[3]["out"]
    assert len(warn) == 1 and "truncated or corrupted" in warn[0], warn
    assert len(data.read_bytes()) > len(blob) // 2  # rewritten
    res, warn, _ = _run(populated_light[1], {cache.ENV: str(root)})
    assert res["hits"] == 1 and not warn
    # a truncated index: the same
    (index,) = data.parent.glob("*.nbi")
    index.write_bytes(index.read_bytes()[:10])
    res, warn, _ = _run(populated_light[1], {cache.ENV: str(root)})
    assert res["misses"] == 1 and res["out"] == populated_light[3]["out"] and len(warn) == 1, warn


def test_a_directory_others_can_write_is_refused(populated_light, tmp_path):
    root = _copy_cache(populated_light, tmp_path / "c")
    root.chmod(0o777)
    res, warn, _ = _run(populated_light[1], {cache.ENV: str(root)})
    assert res["misses"] == 1 and res["hits"] == 0 and res["out"] == populated_light[3]["out"]
    assert len(warn) == 1 and "writable by group or others" in warn[0], warn
    root.chmod(0o700)
    # an entry file others can write is not loaded (and is replaced by a private one)
    (data,) = _key_dir(populated_light, root).glob("*.nbc")
    data.chmod(0o666)
    res, warn, _ = _run(populated_light[1], {cache.ENV: str(root)})
    assert res["misses"] == 1 and len(warn) == 1 and "writable by group or others" in warn[0]
    assert stat.S_IMODE(data.stat().st_mode) == 0o600


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root to give the directory to another user")
def test_a_directory_of_another_user_is_refused(populated_light, tmp_path):
    root = _copy_cache(populated_light, tmp_path / "c")
    os.chown(root, 65534, 65534)
    res, warn, _ = _run(populated_light[1], {cache.ENV: str(root)})
    assert res["misses"] == 1 and len(warn) == 1 and "owned by uid 65534" in warn[0], warn


def test_trust_rules():
    """:func:`cache.trust_problem` on synthetic stat results (the module docstring's rules)."""
    uid = os.geteuid()

    def st(mode, owner=uid):
        return os.stat_result((stat.S_IFDIR | mode, 0, 0, 0, owner, 0, 0, 0, 0, 0))

    p = Path("/x")
    assert cache.trust_problem(p, st(0o700), own=True) is None
    assert cache.trust_problem(p, st(0o755), own=True) is None
    assert "writable by group or others" in cache.trust_problem(p, st(0o775), own=True)
    assert "owned by uid" in cache.trust_problem(p, st(0o700, uid + 1), own=True)
    assert cache.trust_problem(p, st(0o1777, 0), own=False) is None  # /tmp
    assert "not sticky" in cache.trust_problem(p, st(0o777, 0), own=False)
    assert cache.trust_problem(p, st(0o755, 0), own=False) is None
    assert cache.trust_problem(p, st(0o775), own=False) is None  # a user-private group's home
    assert "not by you or root" in cache.trust_problem(p, st(0o755, uid + 1), own=False)


def test_cache_root_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(cache.ENV, str(tmp_path / "here"))
    assert cache.cache_root() == tmp_path / "here"
    monkeypatch.setenv(cache.ENV, "off")
    assert cache.cache_root() is None
    monkeypatch.delenv(cache.ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_root() == tmp_path / "xdg" / "bipedal-testbed"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "h"))
    assert cache.cache_root() == tmp_path / "h" / ".cache" / "bipedal-testbed"


def test_the_project_kernels_use_this_cache():
    """The real kernels carry the cache (or run in memory, as the environment says)."""
    from reduced_model.solvers.base import FixedStepBatch
    from reduced_model.solvers.compiled import Compiled, demo_case

    body, foot, y = demo_case()
    Compiled(parallel=False).rollout(FixedStepBatch(body=body, foot=foot, y0=y[None], n_steps=2))
    tree, state = cache.project_kernels()
    assert tree.name == "_kernels" and (tree / "rolling.py").exists()
    assert textwrap.shorten(state.describe(), 200)
    if state.path is not None:
        assert state.path.name == f"numba-{state.key}"
        assert any(state.path.glob("fixed.rollouts-*.nbi"))
