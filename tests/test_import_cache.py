"""``import suspension_env`` where numba finds no writable cache directory:
the kernels fall back to a per-user temporary cache directory, or to no caching, with
one warning (:mod:`suspension_env.envs._jit`).  Each check runs in a fresh interpreter
(``sys.executable``) because numba picks the cache directory at import."""

import json
import os
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

import suspension_env

PKG = Path(suspension_env.__file__).parent
WARNING = "suspension_env: numba found no writable cache directory"
NOBODY = 65534
UID = os.getuid() if hasattr(os, "getuid") else "user"  # as in _jit._fallback_dir

# ``patch``: what numba's cache-directory search is replaced with before the import;
# ``step``: also build an env and step it (compiles, or loads from the cache)
_SCRIPT = """
import json
from numba.core import caching
impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
user_dir = (getattr(caching, "UserProvidedCacheLocator", None)
            or caching._UserProvidedCacheLocator)

class NoLocator:
    @classmethod
    def from_function(cls, py_func, py_file):
        return None

locators = {{"none": [NoLocator], "user_dir_only": [user_dir]}}
if {patch!r}:
    impl._locator_classes = locators[{patch!r}]

import numba
import suspension_env
from suspension_env.envs import _kernels, roads

kernels = [_kernels.car_step, _kernels.cars_step, roads._ou_tracks, roads._wheel_rows]
out = {{"file": suspension_env.__file__, "config_cache_dir": numba.config.CACHE_DIR,
        "paths": [k.stats.cache_path for k in kernels]}}
if {step!r}:
    import gymnasium
    env = gymnasium.make("QuarterCarMR-v0")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    out["hits"] = sum(sum(k.stats.cache_hits.values()) for k in kernels)
    out["misses"] = sum(sum(k.stats.cache_misses.values()) for k in kernels)
print(json.dumps(out))
"""


def _env(pythonpath, tmpdir, **extra):
    """The test's environment minus any cache directory numba would use, plus ``extra``."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME", "PYTHONWARNINGS")}
    env.update(PYTHONPATH=str(pythonpath), TMPDIR=str(tmpdir), **extra)
    return env


def _run(env, patch="", step=False, prefix=(), cwd=None):
    """Runs :data:`_SCRIPT`; returns its JSON and how many times the warning was shown
    (``-W always``: the count is the package's doing, not the warnings filter's)."""
    proc = subprocess.run([*prefix, sys.executable, "-W", "always::RuntimeWarning", "-c",
                           _SCRIPT.format(patch=patch, step=step)],
                          env=env, cwd=cwd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr.count(WARNING)


def _step_twice(env, fallback, **kw):
    """Cold run (compiles into ``fallback``), then warm run (loads everything from it)."""
    for run in ("cold", "warm"):
        out, warnings = _run(env, step=True, **kw)
        assert warnings == 1
        assert all(p.startswith(fallback) for p in out["paths"]), out
        assert os.listdir(out["paths"][0])
        if run == "cold":
            assert out["misses"] > 0
        else:
            assert out["misses"] == 0 and out["hits"] > 0, out
    return out


def _open_tree(path):
    for root, _dirs, _files in os.walk(path):
        os.chmod(root, 0o700)


@pytest.fixture
def world_tmp():
    """A temporary directory other users can reach (pytest's ``tmp_path`` is 0o700)."""
    path = Path(tempfile.mkdtemp(prefix="suspension_env-test-"))
    path.chmod(0o755)
    try:
        yield path
    finally:
        _open_tree(path)
        shutil.rmtree(path, ignore_errors=True)


def _unprivileged():
    """The command prefix that runs a command as a user file permissions apply to, or
    ``None``."""
    if not hasattr(os, "geteuid"):
        return None
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        return None
    return [setpriv, f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups"]


def test_read_only_install_and_home(world_tmp):
    """The real case: the package and ``HOME`` read-only, no ``NUMBA_CACHE_DIR`` or
    ``XDG_CACHE_HOME``, run by a user permissions apply to (root ignores them).  The
    kernels are cached in the per-user temporary directory: the second process loads
    them from there instead of compiling."""
    prefix = _unprivileged()
    if prefix is None:
        pytest.skip("runs as root and setpriv is not available: cannot make the install "
                    "read-only for the child process")
    probe = subprocess.run([*prefix, sys.executable, "-c", "import numba, gymnasium, scipy"],
                           cwd=world_tmp, capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"uid {NOBODY} cannot run {sys.executable} with its packages: "
                    f"{probe.stderr.strip().splitlines()[-1:]}")
    site = world_tmp / "site"
    shutil.copytree(PKG, site / "suspension_env",
                    ignore=shutil.ignore_patterns("__pycache__"))
    home = world_tmp / "home"
    home.mkdir()
    tmp = world_tmp / "tmp"
    tmp.mkdir()
    tmp.chmod(0o1777)  # like /tmp
    for root, _dirs, files in os.walk(site):
        for f in files:
            os.chmod(os.path.join(root, f), 0o444)
    for d in (*(root for root, _d, _f in os.walk(site)), home):
        os.chmod(d, 0o555)

    env = _env(site, tmp, HOME=str(home))
    uid = os.geteuid() if not prefix else NOBODY
    fallback = str(tmp / f"suspension_env-numba-{uid}")
    out = _step_twice(env, fallback, prefix=prefix, cwd=home)
    assert out["file"].startswith(str(site))
    assert not any(p for p, _d, _f in os.walk(site) if p.endswith("__pycache__"))
    assert stat.S_IMODE(os.stat(fallback).st_mode) == 0o700


def test_no_locator_falls_back_to_temporary_cache(tmp_path):
    """Emulated (as any user): numba's search finds nothing but ``NUMBA_CACHE_DIR``,
    which is unset; the kernels get the per-user temporary directory, numba's setting is
    restored, one warning."""
    env = _env(PKG.parent, tmp_path)
    out, warnings = _run(env, patch="user_dir_only")
    fallback = str(tmp_path / f"suspension_env-numba-{UID}")
    assert warnings == 1
    assert all(p.startswith(fallback) for p in out["paths"]), out
    assert out["config_cache_dir"] == ""


@pytest.mark.parametrize("case", ["dir_blocked", "dir_unusable"])
def test_no_cache_as_last_resort(tmp_path, case):
    """The temporary directory cannot be created (a file is in the way), or numba cannot
    use it either: no caching, one warning saying so."""
    if case == "dir_blocked":
        (tmp_path / f"suspension_env-numba-{UID}").write_text("")
    out, warnings = _run(_env(PKG.parent, tmp_path),
                         patch="user_dir_only" if case == "dir_blocked" else "none")
    assert warnings == 1
    assert out["paths"] == [None] * 4


def test_normal_path_has_no_warning(tmp_path):
    out, warnings = _run({**os.environ, "PYTHONPATH": str(PKG.parent)})
    assert warnings == 0
    assert all(p and "suspension_env-numba-" not in p for p in out["paths"]), out


@pytest.mark.slow
def test_no_locator_step_uses_temporary_cache(tmp_path):
    """As :func:`test_read_only_install_and_home` but emulated, for where it is skipped
    (compiles the kernels once more)."""
    fallback = str(tmp_path / f"suspension_env-numba-{UID}")
    _step_twice(_env(PKG.parent, tmp_path), fallback, patch="user_dir_only")
