"""agents.cluster on a local Ray (2 CPUs, started and stopped here): the sweep writes
every run's files, skips finished runs, retries a killed trial from its checkpoint, and
the local Ray listens on the loopback interface only."""

import glob
import json
import os
import signal
import threading
import time

import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("stable_baselines3")

from agents import cluster, ray_tasks, tables  # noqa: E402
from agents.runs import TRIAL_FILE, RunSpec, run_dir  # noqa: E402
from tests.markdown_rows import table_rows  # noqa: E402

TINY = {"n_envs": 2, "eval_freq": 256, "eval_episodes": 2, "checkpoint_freq": 256}


def _specs(envs, algos, seeds, out, timesteps, **kw) -> list[RunSpec]:
    """The sweep of ``train.py --ray``: one run per (env, algo, seed) under ``out``."""
    return [RunSpec(e, a, run_dir(out, e, a, s), s, timesteps, tensorboard=False,
                    **{**TINY, **kw}) for e in envs for a in algos for s in seeds]


@pytest.fixture(scope="module")
def local_ray():
    ray_tasks.start(num_cpus=2)
    yield
    ray.shutdown()


def _ray_pids() -> set[int]:
    """The processes of the local Ray: its servers and workers."""
    names = ("gcs_server", "raylet", "default_worker", "ray::", "dashboard", "agent.py",
             "log_monitor", "monitor.py", "runtime_env")
    pids = set()
    for d in glob.glob("/proc/[0-9]*"):
        try:
            with open(f"{d}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if "ray" in cmd and any(n in cmd for n in names):
            pids.add(int(os.path.basename(d)))
    return pids


def _listening(pids) -> list[tuple[int, str]]:
    """``(pid, local address)`` of the listening TCP sockets of ``pids`` (from /proc)."""
    inodes = {}
    for pid in pids:
        for fd in glob.glob(f"/proc/{pid}/fd/*"):
            try:
                link = os.readlink(fd)
            except OSError:
                continue
            if link.startswith("socket:["):
                inodes[link[8:-1]] = pid
    out = []
    for table, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        with open(table) as f:
            for line in f.readlines()[1:]:
                cols = line.split()
                if cols[3] != "0A" or cols[9] not in inodes:  # 0A: LISTEN
                    continue
                hexip = cols[1].split(":")[0]
                assert len(hexip) == width
                out.append((inodes[cols[9]], hexip))
    return out


def _is_loopback(hexip: str) -> bool:
    if len(hexip) == 8:  # little-endian IPv4: 127.x.x.x ends in 7F
        return hexip.endswith("7F")
    # IPv6 ::1, or the v4-mapped 127.x (::ffff:127.x.x.x)
    return hexip == "0" * 24 + "01000000" or (hexip[:24] == "0" * 16 + "FFFF0000"
                                              and hexip.endswith("7F"))


@pytest.mark.skipif(not os.path.exists("/proc/net/tcp"), reason="reads Linux's /proc")
def test_local_ray_listens_on_loopback_only(local_ray):
    assert {n["NodeManagerAddress"] for n in ray.nodes()} == {"127.0.0.1"}
    sockets = _listening(_ray_pids())
    assert sockets, "found no listening socket of the local Ray"
    assert [s for s in sockets if not _is_loopback(s[1])] == []


def test_sweep_writes_every_run_and_skips_finished_runs(local_ray, tmp_path):
    out = str(tmp_path)
    envs, algos = ["QuarterCarMR-v0", "FullCarMR-v0"], ["ppo", "sac"]
    specs = _specs(envs, algos, [0], out, 256)
    runs = cluster.sweep(specs)
    assert [(r["env_id"], r["algo"]) for r in runs] == [(e, a) for e in envs for a in algos]
    for r in runs:
        path = run_dir(out, r["env_id"], r["algo"], 0)
        for name in ("policy.safetensors", "run.json", "eval/evaluations.npz",
                     TRIAL_FILE):
            assert os.path.exists(os.path.join(path, name)), (path, name)
        # the record names the local command that makes the same run
        assert r["command"].startswith(f"train.py --env {r['env_id']} --algo {r['algo']} ")
        assert f"--out {path}" in r["command"]
    rows = cluster.sweep_summary(specs)
    assert len(rows) == 4 and all(r["seeds"] == 1 for r in rows)
    assert ["QuarterCarMR-v0", "sac", "1"] in [r[:3] for r in
                                               table_rows(tables.sweep_markdown(rows))]
    # started again: nothing is trained (no new attempt), the same records come back
    again = cluster.sweep(specs)
    assert again == runs
    for r in runs:
        with open(os.path.join(run_dir(out, r["env_id"], r["algo"], 0),
                               TRIAL_FILE)) as f:
            assert len(json.load(f)["attempts"]) == 1
    # another budget is another configuration: retrained, not reported from the old run
    # (or refused, on request); the other runs are left as they are
    from agents.runs import RunDirectoryError
    with pytest.raises(RunDirectoryError, match="another configuration"):
        cluster.sweep(_specs(["QuarterCarMR-v0"], ["ppo"], [0], out, 512),
                      on_mismatch="refuse")
    longer = cluster.sweep(_specs(["QuarterCarMR-v0"], ["ppo"], [0], out, 512))
    assert longer[0]["timesteps_requested"] == 512 and longer[0] != runs[0]
    assert longer[0]["config_digest"] != runs[0]["config_digest"]


# (slow, ~40 s each on 2 cores: run with -m slow; the default suite keeps the
# sweep, ASHA and address tests of the same code)
@pytest.mark.slow
def test_a_killed_trial_is_retried_and_resumes_from_its_checkpoint(local_ray, tmp_path):
    out = str(tmp_path)
    path = run_dir(out, "QuarterCarMR-v0", "ppo", 3)
    result = {}

    def go():
        result["runs"] = cluster.sweep(_specs(["QuarterCarMR-v0"], ["ppo"], [3], out,
                                              12_000), max_retries=2)
    thread = threading.Thread(target=go)
    thread.start()
    deadline = time.time() + 120
    trial_file = os.path.join(path, TRIAL_FILE)
    while time.time() < deadline and not (
            os.path.exists(trial_file) and glob.glob(os.path.join(path, "checkpoints",
                                                                  "ckpt_*.zip"))):
        time.sleep(0.2)
    time.sleep(0.5)  # (let the first checkpoint's files be written whole)
    with open(trial_file) as f:
        pid = json.load(f)["attempts"][0]["pid"]
    assert not os.path.exists(os.path.join(path, "run.json"))
    os.kill(pid, signal.SIGKILL)
    thread.join(timeout=300)
    assert not thread.is_alive()
    run = result["runs"][0]
    with open(trial_file) as f:
        attempts = json.load(f)["attempts"]
    assert len(attempts) == 2 and attempts[1]["pid"] != pid
    assert run["resumed_from"] and run["resumed_from"] > 0
    assert run["timesteps_requested"] == 12_000 and run["timesteps"] >= 12_000


def test_without_ray_the_hint_names_the_extra(monkeypatch):
    import builtins
    real = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray":
            raise ImportError("No module named 'ray'")
        return real(name, *args, **kwargs)
    monkeypatch.setattr(builtins, "__import__", no_ray)
    with pytest.raises(ImportError, match=r"cluster' extra"):
        ray_tasks.require_ray()


def test_train_cli_ray_sweep_prints_the_summary_over_seeds(local_ray, tmp_path, capsys,
                                                           monkeypatch):
    from agents.cli import main
    monkeypatch.chdir(tmp_path)  # --out relative to here, not to the workers' directory
    runs = main(["--ray", "--env", "QuarterCarMR-v0", "--algo", "ppo", "--seeds", "0", "1",
                 "--timesteps", "256", "--n-envs", "2", "--eval-freq", "256",
                 "--eval-episodes", "2", "--checkpoint-freq", "256", "--out", "sweep"])
    assert (tmp_path / "sweep" / "QuarterCarMR-v0-ppo-s1" / "run.json").exists()
    assert [r["seed"] for r in runs] == [0, 1]
    assert runs[0]["train_seeds"] != runs[1]["train_seeds"]  # never a shared env stream
    assert ["QuarterCarMR-v0", "ppo", "2"] in [r[:3] for r in
                                             table_rows(capsys.readouterr().out)]


def test_benchmark_on_ray_equals_the_local_benchmark(local_ray, tmp_path):
    """Same rows, same order, same numbers: baselines and a pretrained agent, two roads
    and two speeds, so that the work splits into 12 (policy, road, speed) tasks."""
    from agents import benchmark, protocol
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    agent = os.path.join(root, "agents", "pretrained", "QuarterCarMR-v0", "ppo-c20-s0")
    if not os.path.isdir(agent):
        agent = sorted(glob.glob(os.path.join(root, "agents", "pretrained",
                                              "QuarterCarMR-v0", "*")))[0]
    grid = dict(env_id="QuarterCarMR-v0", policies=["passive", "skyhook", agent],
                plants=["nominal", "random:2"], roads=["iso:C", "bump"], speeds=[10, 20],
                seeds=2, seconds=3.0)
    local = protocol.benchmark(**grid)
    on_ray = protocol.benchmark(**grid, ray=True)
    assert len(local) == 3 * 2 * 2 * 3 * 2
    # (as JSON, where NaN, the quarter car's pitch, equals itself)
    assert json.dumps(on_ray) == json.dumps(local)
    # and the CLI writes the same files
    benchmark.main(["--env", "QuarterCarMR-v0", "--policies", "passive", "skyhook", "--plants",
             "nominal", "--roads", "iso:C", "--speeds", "20", "--cells", "--seeds", "2",
             "--seconds", "3", "--out", str(tmp_path / "a")])
    benchmark.main(["--env", "QuarterCarMR-v0", "--policies", "passive", "skyhook", "--plants",
             "nominal", "--roads", "iso:C", "--speeds", "20", "--cells", "--seeds", "2",
             "--seconds", "3", "--out", str(tmp_path / "b"), "--ray"])
    for name in ("episodes.csv", "summary.csv", "summary.json", "summary.md"):
        assert (tmp_path / "a" / name).read_text() == (tmp_path / "b" / name).read_text()


def test_tune_search_with_asha_writes_the_best_block_back(local_ray, tmp_path):
    """A tiny Ray Tune search (4 trials, ASHA) over a space file: every trial reports its
    evaluation returns, the best trial's values go back into the YAML block, and
    train.py trains from the written file."""
    from agents import tuning
    from agents.config import load_hyperparams
    from agents.training import train
    space = tmp_path / "space.yml"
    space.write_text("default: {gamma: {choice: [0.9]}}\n"
                     "QuarterCarMR-v0:\n"
                     "  learning_rate: {loguniform: [1.0e-4, 1.0e-3]}\n"
                     "  n_epochs: {choice: [1, 2]}\n")
    spec = RunSpec("QuarterCarMR-v0", "ppo", str(tmp_path / "tune"), timesteps=1024,
                   n_envs=2, eval_freq=256, eval_episodes=2)
    results = tuning.search(spec, str(space), samples=4, grace=256)
    assert len(results) == 4 and not results.errors
    # the trials ASHA let run to the budget saved their runs whole
    for r in results:
        if r.metrics[tuning.TIME_ATTR] >= 1024:
            trial_dir = tmp_path / "tune" / "QuarterCarMR-v0-ppo" / r.metrics["trial_id"]
            assert (trial_dir / "run.json").exists() and (trial_dir / "policy.safetensors").exists()
    for r in results:
        assert tuning.METRIC in r.metrics and r.metrics[tuning.TIME_ATTR] >= 256
        hp = r.config["hyperparams"]
        assert 1e-4 <= hp["learning_rate"] <= 1e-3 and hp["n_epochs"] in (1, 2)
    block = tuning.best_block(results, "QuarterCarMR-v0", "ppo")
    best = tuning.best_result(results)
    # the best of those that ran the whole budget (ASHA may stop the others early)
    assert best.metrics[tuning.TIME_ATTR] == max(r.metrics[tuning.TIME_ATTR] for r in results)
    assert best.metrics[tuning.METRIC] == max(
        r.metrics[tuning.METRIC] for r in results
        if r.metrics[tuning.TIME_ATTR] == best.metrics[tuning.TIME_ATTR])
    path = tmp_path / "best.yml"
    tuning.write_best(str(path), block, "test")
    hp = load_hyperparams("ppo", "QuarterCarMR-v0", str(path))
    assert hp["learning_rate"] == best.config["hyperparams"]["learning_rate"]
    assert hp["n_epochs"] == best.config["hyperparams"]["n_epochs"]
    assert hp["gamma"] == load_hyperparams("ppo", "QuarterCarMR-v0")["gamma"]  # kept
    run = train("QuarterCarMR-v0", "ppo", 256, 0, str(tmp_path / "run"), n_envs=2,
                hyperparams=str(path), progress_bar=False, tensorboard=False)
    assert run["hyperparams"]["n_epochs"] == best.config["hyperparams"]["n_epochs"]
    # run again: Tune restores the finished search, nothing is trained again
    again = tuning.search(spec, str(space), samples=4, grace=256)
    assert sorted(r.path for r in again) == sorted(r.path for r in results)


SMOKE_PPO = ("default:\n  normalize: true\n  n_envs: 2\n  n_steps: 64\n  batch_size: 64\n"
             "  n_epochs: 1\n  policy_kwargs: \"dict(net_arch=[16, 16])\"\n")


def test_search_trains_validates_records_and_resumes(local_ray, tmp_path, monkeypatch):
    """agents.search is the Tune search with the validation objective over named
    candidates: every (candidate, seed) trains and is validated, the record and the
    table follow, a second call trains nothing, --report rebuilds it without Ray.  The
    paths are given relative to the working directory, as a user types them (the Ray
    workers run elsewhere)."""
    from agents import load_policy, search
    from agents.tables import search_markdown
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ppo.yml").write_text(SMOKE_PPO)
    space = tmp_path / "space.yml"
    space.write_text("default:\n  candidates:\n    base: {}\n    smaller_lr:\n"
                     "      hyperparams: {learning_rate: !!float 1e-5}\n"
                     "      env_kwargs: {reward_weights: {tire: 0.5}}\n")
    out = str(tmp_path / "search")
    args = ["--env", "QuarterCarMR-v0", "--space", "space.yml", "--conf-file", "ppo.yml",
            "--timesteps", "128", "--seeds", "3", "--val-seeds", "1", "--val-seconds", "1",
            "--out", "search"]
    record = search.main(args)
    assert os.path.exists(os.path.join(out, "space.json"))
    assert [(r["candidate"], r["seed"]) for r in record["runs"]] == [("base", 3),
                                                                     ("smaller_lr", 3)]
    run_dir = os.path.join(out, "space", "smaller_lr-s3")
    with open(os.path.join(run_dir, "run.json")) as f:
        run = json.load(f)
    assert run["hyperparams"]["learning_rate"] == 1e-5
    assert run["env_kwargs"] == {"reward_weights": {"tire": 0.5}}
    assert run["selected"] in ("final", "best") and run["seed"] == 3
    assert load_policy(run_dir).which == run["selected"]
    assert set(record["references"]) == {"passive", "lqr", "lqg"}
    table = search_markdown(record)
    assert ["smaller_lr", "learning_rate=1e-05, reward_weights={'tire': 0.5}"] in [
        r[:2] for r in table_rows(table)]
    model = os.path.join(out, "space", "base-s3", "policy.safetensors")
    mtime = os.path.getmtime(model)
    again = search.main(args)  # a second call validates again but does not retrain
    assert os.path.getmtime(model) == mtime
    assert [r["a_w"] for r in again["runs"]] == [r["a_w"] for r in record["runs"]]
    report = search.main(args + ["--report"])  # from the run.json files alone
    assert [r["a_w"] for r in report["runs"]] == [r["a_w"] for r in record["runs"]]
    with pytest.raises(FileNotFoundError, match="--report: no finished run"):
        search.main([*args[:-1], "elsewhere", "--report"])
    bad = tmp_path / "bad.yml"
    bad.write_text("default:\n  candidates:\n    x: {hyperparam: {}}\n")
    with pytest.raises(ValueError, match="candidate 'x' may only have"):
        search.load_candidates(str(bad), "QuarterCarMR-v0")
    bad.write_text("default:\n  gamma: {choice: [0.9, 0.99]}\n")
    with pytest.raises(ValueError, match="named candidates only"):
        search.load_candidates(str(bad), "QuarterCarMR-v0")


def test_a_search_validates_every_candidate_on_the_same_cells(tmp_path):
    """Candidates over drawn conditions are validated on the grid's road cells, the rest
    at class C and 20 m/s; a search mixing them is refused (their scores would not be
    comparable), and the record's table says which cells it scored."""
    from agents import search
    from agents.protocol import GRID_OBJECTIVE
    from agents.tables import search_markdown
    conf = tmp_path / "ppo.yml"
    conf.write_text(SMOKE_PPO.replace("default:\n", "default:\n  env_kwargs: {road: 'iso:A-D'}\n",
                                      1))
    drawn = {"base": {}, "fast": {"env_kwargs": {"speed": [20.0, 35.0]}}}
    assert len(search.search_cells("QuarterCarMR-v0", "ppo", str(conf), drawn)) == 9
    with pytest.raises(ValueError, match="validated on different cells"):
        search.search_cells("QuarterCarMR-v0", "ppo", str(conf),
                            {**drawn, "one": {"env_kwargs": {"road": "iso:C"}}})
    assert search.search_cells("QuarterCarMR-v0", "ppo", None, {"base": {}}) == [
        ("iso:C", 20.0)]
    cells = [["iso:B", 10.0], ["iso:D", 30.0]]
    record = {"algo": "ppo", "env_id": "QuarterCarMR-v0", "timesteps": 10, "seeds": [0, 1],
              "wall_seconds": 60.0,
              "validation": {"corners": 4, "seeds_per_corner": 1, "seconds": 30.0,
                             "cells": cells, "objective": GRID_OBJECTIVE},
              "references": {"passive": {"a_w": 1.0, GRID_OBJECTIVE: 0.0}},
              "space": {"base": {"hyperparams": {}, "env_kwargs": {}}},
              "runs": [{"candidate": "base", "a_w": 0.8, GRID_OBJECTIVE: -12.0,
                        "wall_seconds": 30.0},
                       {"candidate": "base", "a_w": 0.9, GRID_OBJECTIVE: -4.0,
                        "wall_seconds": 30.0}]}
    table = search_markdown(record)
    assert "the 2 cells of iso:B, iso:D x 10, 30 m/s" in table
    assert ["base", "-", "0.850", "-8.0 %", "-12.0 to -4.0 %"] in [r[:5] for r in
                                                                   table_rows(table)]


def test_every_committed_space_file_is_one_format():
    """The hand searches' candidates and the Tune spaces are read by one loader."""
    from agents import tuning
    from suspension_env.envs import ENV_SPECS
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    files = glob.glob(os.path.join(root, "agents", "hyperparams", "search", "*-v0-*.yml"))
    assert len(files) >= 8
    files.append(os.path.join(root, "agents", "hyperparams", "search", "sac.yml"))
    for path in files:
        assert tuning.load_space(path, "HalfCarMR-v0").candidates, path
    for env_id in ENV_SPECS:
        assert tuning.load_space(os.path.join(root, "agents", "hyperparams", "tune",
                                              "ppo.yml"), env_id).sampled


def test_sac_searches_double_sb3s_entropy_target():
    """Every SAC search's ``entropy-target-x2`` candidate is twice SB3's default target
    (minus the action dimension) for the env it is searched on."""
    import gymnasium as gym

    from agents import tuning
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    search = os.path.join(root, "agents", "hyperparams", "search")
    pairs = [(os.path.join(search, "sac.yml"), e) for e in
             ("QuarterCarMR-v0", "QuarterCarSharp-v0", "HalfCarSharp-v0", "FullCarMR-v0",
              "FullCarSharp-v0")]
    pairs += [(os.path.join(search, f"{e}-sac.yml"), e)
              for e in ("HalfCarMR-v0", "QuarterCarMotor-v0")]
    for path, env_id in pairs:
        candidates = tuning.load_space(path, env_id).candidates
        action_dim = gym.make(env_id).action_space.shape[0]
        target = candidates["entropy-target-x2"]["hyperparams"]["target_entropy"]
        assert target == -2.0 * action_dim, (path, env_id)
        assert "start" in candidates and candidates["start"] == {"hyperparams": {},
                                                                  "env_kwargs": {}}


def test_space_file_errors_name_the_key(tmp_path):
    from agents import tuning
    bad = tmp_path / "bad.yml"
    bad.write_text("default:\n  learning_rate: {normal: [0, 1]}\n")
    with pytest.raises(ValueError, match="'learning_rate' must be one of"):
        tuning.load_space(str(bad), "HalfCarMR-v0")
    bad.write_text("HalfCarMR-v0:\n  gamma: {uniform: [0.9]}\n")
    with pytest.raises(ValueError, match=r"'gamma': uniform needs \[low, high\]"):
        tuning.load_space(str(bad), "HalfCarMR-v0")
    with pytest.raises(ValueError, match="no block for FullCarMR-v0 and no default"):
        tuning.load_space(str(bad), "FullCarMR-v0")
    # the committed file has a block for every env id, each a valid space
    from suspension_env.envs import ENV_SPECS
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    committed = os.path.join(root, "agents", "hyperparams", "tune", "ppo.yml")
    for env_id in ENV_SPECS:
        assert "learning_rate" in tuning.load_space(committed, env_id).hyperparams


# (slow, ~40 s each on 2 cores: run with -m slow; the default suite keeps the
# sweep, ASHA and address tests of the same code)
@pytest.mark.slow
def test_a_killed_tune_trial_is_restarted_and_resumes(local_ray, tmp_path):
    from agents import tuning
    space = tmp_path / "space.yml"
    space.write_text("default:\n  n_epochs: {choice: [1]}\n")
    out = tmp_path / "tune"
    result = {}

    def go():
        spec = RunSpec("QuarterCarMR-v0", "ppo", str(out), timesteps=12_000,
                       **{**TINY, "eval_freq": 1024})
        result["grid"] = tuning.search(spec, str(space), samples=1, max_failures=2)
    thread = threading.Thread(target=go)
    thread.start()
    deadline = time.time() + 120
    while time.time() < deadline and not (glob.glob(str(out / "*" / "*" / TRIAL_FILE))
                                          and glob.glob(str(out / "*" / "*" / "checkpoints"
                                                            / "ckpt_*.zip"))):
        time.sleep(0.2)
    time.sleep(0.5)
    trial_file = glob.glob(str(out / "*" / "*" / TRIAL_FILE))[0]
    with open(trial_file) as f:
        pid = json.load(f)["attempts"][0]["pid"]
    os.kill(pid, signal.SIGKILL)
    thread.join(timeout=300)
    assert not thread.is_alive()
    grid = result["grid"]
    assert len(grid) == 1 and not grid.errors
    with open(trial_file) as f:
        assert len(json.load(f)["attempts"]) == 2
    with open(os.path.join(os.path.dirname(trial_file), "run.json")) as f:
        run = json.load(f)
    assert run["resumed_from"] > 0 and run["timesteps_requested"] == 12_000
    # the restarted trial went on reporting, past the checkpoint it resumed from
    assert grid[0].metrics[tuning.TIME_ATTR] > run["resumed_from"]


def test_sweep_on_a_running_cluster_named_by_ray_address(tmp_path):
    """The path to a cluster: a Ray started by another process (its head, on the
    loopback, 1 CPU), and a sweep in a third process that reaches it through
    RAY_ADDRESS alone."""
    import subprocess
    import sys
    env = {**os.environ, ray_tasks.LOCAL_ONLY_ENV: "0"}
    head = subprocess.Popen(
        [sys.executable, "-c", "import sys, ray; ray.init(num_cpus=1, include_dashboard="
         "False); print(ray.get_runtime_context().gcs_address, flush=True); "
         "sys.stdin.read()"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        env=env)
    try:
        address = head.stdout.readline().strip()
        assert address.startswith("127.0.0.1:")
        out = str(tmp_path / "out" / "QuarterCarMR-v0-ppo-s0")
        code = ("from agents import cluster; from agents.runs import RunSpec; import ray; "
                f"runs = cluster.sweep([RunSpec('QuarterCarMR-v0', 'ppo', {out!r}, 0, 256, "
                f"tensorboard=False, **{TINY!r})]); "
                "print('cpus', ray.cluster_resources()['CPU'])")
        res = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                             text=True, timeout=300, env={**env, "RAY_ADDRESS": address})
        assert "cpus 1.0" in res.stdout  # the head's 1 CPU, not a new local Ray's 2
        assert os.path.exists(tmp_path / "out" / "QuarterCarMR-v0-ppo-s0" / "run.json")
    finally:
        head.stdin.close()  # the head's driver exits, and its Ray with it
        head.wait(timeout=120)
