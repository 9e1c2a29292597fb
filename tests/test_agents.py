"""Training, saving, loading and the first evaluation of Stable-Baselines3 agents."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")
gym = pytest.importorskip("gymnasium")

import suspension_env  # noqa: E402,F401
from agents import load_hyperparams, load_policy  # noqa: E402
from agents.config import HYPERPARAMS, sb3_keywords  # noqa: E402
from agents.seeds import SEED_SPACING  # noqa: E402
from agents.training import train  # noqa: E402
from tests.markdown_rows import table_rows  # noqa: E402

#: tiny settings for smoke runs: updates start at once, small batches
SMOKE = {"ppo": "n_envs: 2\n  n_steps: 64\n  batch_size: 64\n  n_epochs: 1\n",
         "sac": "n_envs: 2\n  learning_starts: 50\n  batch_size: 32\n  buffer_size: 5000\n",
         "td3": "n_envs: 2\n  learning_starts: 50\n  batch_size: 32\n  buffer_size: 5000\n"
                "  noise_type: 'normal'\n  noise_std: 0.1\n",
         "ppo_lstm": "n_envs: 2\n  n_steps: 64\n  batch_size: 64\n  n_epochs: 1\n"}
POLICY = {"ppo_lstm": "MlpLstmPolicy"}


def _yaml(tmp_path, algo):
    p = tmp_path / f"{algo}.yml"
    p.write_text(f"default:\n  normalize: true\n  policy: '{POLICY.get(algo, 'MlpPolicy')}'\n"
                 f"  {SMOKE[algo]}"
                 f"  policy_kwargs: \"dict(net_arch=[16, 16])\"\n")
    return str(p)


def _train(tmp_path, algo, env_id, steps=300, **kw):
    out = str(tmp_path / f"{algo}-{env_id}")
    run = train(env_id, algo, steps, seed=1, out=out, hyperparams=_yaml(tmp_path, algo),
                eval_freq=10**9, eval_episodes=2, checkpoint_freq=10**9, progress_bar=False,
                tensorboard=False, **kw)
    return out, run


def test_smoke_training_over_drawn_roads_speeds_and_loads(tmp_path):
    """An agent trained over the conditions a car meets: the road class, the speed and
    the body loads drawn per episode, given as data (``train.py --env-kwargs``'s form);
    the run record keeps them, and the loaded agent drives an episode at a drawn road
    and speed with its loads."""
    from agents import load_policy
    env_kwargs = {"road": "iso:B-D", "speed": (5.0, 35.0), "load": {"events": 2},
                  "episode_seconds": 1.0}
    out, run = _train(tmp_path, "ppo", "HalfCarMR-v0", steps=256, env_kwargs=env_kwargs)
    with open(os.path.join(out, "run.json")) as f:
        recorded = json.load(f)["env_kwargs"]
    assert run["env_kwargs"] == env_kwargs
    assert recorded == {"road": "iso:B-D", "speed": [5.0, 35.0], "load": {"events": 2},
                        "episode_seconds": 1.0}
    agent = load_policy(out)
    env = gym.make("HalfCarMR-v0", **agent.env_kwargs)
    roads, speeds = set(), set()
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        roads.add(info["road"])
        speeds.add(info["speed"])
        assert 5.0 <= info["speed"] <= 35.0 and info["load"] != "none"
    done = False
    while not done:
        obs, _, term, trunc, info = env.step(agent.predict(obs, deterministic=True)[0])
        done = term or trunc
    assert np.isfinite(info["episode_metrics"]["a_w"])
    assert len(speeds) == 4 and roads <= {"iso:B", "iso:C", "iso:D"} and len(roads) > 1
    # selected on the grid's road cells, by the mean of the cells' a_w change
    from agents.protocol import (
        GRID_OBJECTIVE,
        GRID_ROADS,
        GRID_SPEEDS,
        cell_a_w,
        corner_episodes,
        grid_change,
        validate,
    )
    from agents.seeds import VALIDATION_SEED_BASE
    chosen = validate(out, seeds=1, seconds=1.0)
    with open(os.path.join(out, "run.json")) as f:
        val = json.load(f)["validation"]
    cells = [(r, v) for r in GRID_ROADS for v in GRID_SPEEDS]
    assert [tuple(c) for c in val["cells"]] == cells and val["objective"] == GRID_OBJECTIVE
    episodes = corner_episodes("HalfCarMR-v0", 1, VALIDATION_SEED_BASE)
    passive = cell_a_w("passive", "HalfCarMR-v0", cells, episodes, 1.0)
    mine = cell_a_w(load_policy(out), "HalfCarMR-v0", cells, episodes, 1.0)
    assert chosen["score"] == pytest.approx(grid_change(mine, passive), rel=1e-9)
    assert chosen["a_w"] == pytest.approx(np.mean([a for c in cells for a in mine[c]]))
    assert chosen["score"] == min(s[GRID_OBJECTIVE] for s in val["scores"].values())


def test_validation_cells_follow_what_the_run_was_trained_over():
    """One road and speed: selected at class C and 20 m/s, as every single-condition agent
    was; a class range, a list of roads or a speed range: on the grid's road cells."""
    from agents.protocol import (
        GRID_VAL_SEEDS,
        ROAD,
        SPEED,
        VAL_SEEDS,
        validation_cells,
        validation_objective,
        validation_seeds,
    )
    one = [(ROAD, SPEED)]
    for kw in ({}, {"road": "iso:D"}, {"speed": 30.0}, {"road": "iso:B", "preview": 3}):
        assert validation_cells(kw) == one, kw
    assert validation_objective(one) == "a_w" and validation_seeds(one) == VAL_SEEDS
    for kw in ({"road": "iso:A-D"}, {"road": ["iso:B", "bump"]}, {"speed": [5.0, 35.0]}):
        cells = validation_cells(kw)
        assert len(cells) == 9 and ("iso:D", 30.0) in cells, kw
        assert validation_seeds(cells) == GRID_VAL_SEEDS
    with pytest.raises(ValueError, match="speed"):
        validation_cells({"speed": [35.0, 5.0]})


def test_training_and_its_evaluation_see_whole_episodes_without_a_monitor_warning(tmp_path):
    """The adapter reports each episode as SB3's Monitor does, so training wraps it in no
    VecMonitor (SB3 warned at every run that the Monitor statistics would be
    overwritten); the evaluation still counts whole episodes of the env's length."""
    import warnings

    out = str(tmp_path / "run")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        train("QuarterCarMR-v0", "ppo", 256, seed=0, out=out,
              hyperparams=_yaml(tmp_path, "ppo"), eval_freq=128, eval_episodes=2,
              checkpoint_freq=10**9, progress_bar=False, tensorboard=False,
              env_kwargs={"episode_seconds": 0.5})
    texts = [str(w.message) for w in caught]
    assert not [t for t in texts if "Monitor" in t], texts
    with np.load(os.path.join(out, "eval", "evaluations.npz")) as data:
        steps = 0.5 / gym.make("QuarterCarMR-v0").unwrapped.control_dt
        assert data["ep_lengths"].shape[1] == 2 and np.all(data["ep_lengths"] == round(steps))


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3", "ppo_lstm"])
@pytest.mark.parametrize("env_id", ["QuarterCarMR-v0", "FullCarSharp-v0"])
def test_smoke_training_and_identical_reload(tmp_path, algo, env_id):
    """The safe files give the trained model's actions exactly: the same as the model
    still in memory's own export to Stable-Baselines3's format (``export_sb3``), read
    back with SB3's loaders."""
    import pickle

    from agents.config import algo_class
    out, run = _train(tmp_path, algo, env_id, export_sb3=True)
    # SB3 trains whole rollouts (PPO: n_steps x n_envs = 128): the record says so
    assert run["timesteps_requested"] == 300 and run["timesteps"] >= 300
    assert os.path.exists(os.path.join(out, "policy.safetensors"))
    assert not os.path.exists(os.path.join(out, "model.zip"))  # (only the explicit export)
    assert run["train_seeds"] == [SEED_SPACING, SEED_SPACING + 1]
    pol = load_policy(out)
    assert pol.env_id == env_id and pol.env_kwargs == {}
    env = gym.make(env_id)
    obs = np.stack([env.reset(seed=s)[0] for s in range(5)])
    a1, _ = pol.predict(obs)
    # the same through Stable-Baselines3's own loaders, on the explicit export
    with open(os.path.join(out, "sb3", "vecnormalize.pkl"), "rb") as f:
        vn = pickle.load(f)  # (our own file, written by this test's training)
    model = algo_class(algo).load(os.path.join(out, "sb3", "model.zip"), device="cpu")
    a2, _ = model.predict(vn.normalize_obs(obs), deterministic=True)
    assert np.array_equal(a1, a2)
    assert np.array_equal(load_policy(out).predict(obs)[0], a1)
    assert a1.shape == (5,) + env.action_space.shape
    # and the export from the safe files afterwards (agents.convert --export-sb3)
    from agents.convert import export_sb3
    folder = export_sb3(out, str(tmp_path / "export"))
    with open(os.path.join(folder, "vecnormalize.pkl"), "rb") as f:
        vn = pickle.load(f)
    model = algo_class(algo).load(os.path.join(folder, "model.zip"), device="cpu")
    assert np.array_equal(model.predict(vn.normalize_obs(obs), deterministic=True)[0], a1)


def test_resume_continues_from_the_last_checkpoint(tmp_path):
    """A run stopped after its checkpoint at 256 steps (simulated: the run record and
    the final files removed, as a kill before they were written leaves it) resumes
    from there, to the same total, with the evaluation history kept."""
    out = str(tmp_path / "run")
    kw = dict(seed=0, out=out, hyperparams=_yaml(tmp_path, "ppo"), eval_freq=128,
              eval_episodes=2, checkpoint_freq=256, progress_bar=False, tensorboard=False)
    first = train("QuarterCarMR-v0", "ppo", 512, **kw)
    evals = np.load(os.path.join(out, "eval", "evaluations.npz"))["timesteps"].tolist()
    assert evals == [128, 256, 384, 512]
    for f in ("run.json", "policy.safetensors", "normalize.json"):
        os.remove(os.path.join(out, f))
    os.remove(os.path.join(out, "checkpoints", "ckpt_000000000512.zip"))
    run = train("QuarterCarMR-v0", "ppo", 512, resume=True, **kw)
    assert run["resumed_from"] == 256 and run["timesteps"] == 512
    assert run["config_digest"] == first["config_digest"]
    # the history up to the checkpoint is kept, the steps after it are evaluated again
    evals = np.load(os.path.join(out, "eval", "evaluations.npz"))["timesteps"].tolist()
    assert evals == [128, 256, 384, 512]
    assert run["wall_seconds"] > 0
    with pytest.raises(FileNotFoundError, match="does not exist"):
        train("QuarterCarMR-v0", "ppo", 256, resume=True,
              **{**kw, "out": str(tmp_path / "empty")})
    assert not os.path.exists(tmp_path / "empty")


def _set_recorded_best(ckpt: str, value: float) -> None:
    """Rewrite a checkpoint's recorded best mean return (its other members as they are)."""
    import zipfile
    with zipfile.ZipFile(ckpt) as z:
        members = {n: z.read(n) for n in z.namelist()}
    meta = json.loads(members["checkpoint.json"])
    meta["best_mean_reward"] = value
    members["checkpoint.json"] = json.dumps(meta).encode()
    with zipfile.ZipFile(ckpt, "w") as z:
        for n, data in members.items():
            z.writestr(n, data)


def test_resume_keeps_the_best_model_selection(tmp_path):
    """After a resume, a new evaluation replaces ``best/`` only if it beats the best one
    before the checkpoint (the threshold is not reset to minus infinity)."""
    out = str(tmp_path / "run")
    kw = dict(seed=0, out=out, hyperparams=_yaml(tmp_path, "ppo"), eval_freq=128,
              eval_episodes=2, checkpoint_freq=256, progress_bar=False, tensorboard=False)
    train("QuarterCarMR-v0", "ppo", 256, **kw)
    best = json.load(open(os.path.join(out, "best", "best.json")))
    ckpt = os.path.join(out, "checkpoints", "ckpt_000000000256.zip")
    # a checkpoint whose recorded best is unbeatable: no later evaluation may replace it
    _set_recorded_best(ckpt, 1e9)
    for f in ("run.json", "policy.safetensors", "normalize.json"):
        os.remove(os.path.join(out, f))
    train("QuarterCarMR-v0", "ppo", 256 + 0, resume=True, **kw)  # (nothing left to train)
    # the same total: resumed and finished at once; now a longer budget needs a new run
    assert json.load(open(os.path.join(out, "best", "best.json"))) == best
    from agents.runs import RunDirectoryError
    with pytest.raises(RunDirectoryError, match="another configuration"):
        train("QuarterCarMR-v0", "ppo", 1024, resume=True, **kw)
    out2 = str(tmp_path / "run2")
    train("QuarterCarMR-v0", "ppo", 512, **{**kw, "out": out2})
    ckpt2 = os.path.join(out2, "checkpoints", "ckpt_000000000256.zip")
    _set_recorded_best(ckpt2, 1e9)
    best_before = json.load(open(os.path.join(out2, "best", "best.json")))
    assert best_before["steps"] <= 512
    for f in ("run.json", "policy.safetensors", "normalize.json"):
        os.remove(os.path.join(out2, f))
    os.remove(os.path.join(out2, "checkpoints", "ckpt_000000000512.zip"))
    os.remove(os.path.join(out2, "best", "best.json"))  # (as if best/ was from before 256)
    best_files = open(os.path.join(out2, "best", "policy.safetensors"), "rb").read()
    train("QuarterCarMR-v0", "ppo", 512, resume=True, **{**kw, "out": out2})
    # evaluations at 384 and 512 ran, but none beat the threshold: best/ is untouched
    assert np.load(os.path.join(out2, "eval", "evaluations.npz"))["timesteps"].tolist() == \
        [128, 256, 384, 512]
    assert open(os.path.join(out2, "best", "policy.safetensors"), "rb").read() == best_files


def test_resume_skips_damaged_checkpoints_at_every_cut(tmp_path):
    """A checkpoint cut off at any point (every 1 % of its length) is detected
    (``read_checkpoint``: zip CRCs, metadata, a whole tensor load), and a resume falls
    back to the newest whole one before it."""
    from agents.runs import checkpoint_path, latest_checkpoint, read_checkpoint
    out = str(tmp_path / "run")
    kw = dict(seed=0, out=out, hyperparams=_yaml(tmp_path, "ppo"), eval_freq=10**9,
              eval_episodes=2, checkpoint_freq=128, progress_bar=False, tensorboard=False)
    train("QuarterCarMR-v0", "ppo", 384, **kw)
    newest = checkpoint_path(out, 384)
    data = open(newest, "rb").read()
    for pct in range(1, 100):
        with open(newest, "wb") as f:
            f.write(data[:len(data) * pct // 100])
        with pytest.raises(ValueError, match="damaged|step count"):
            read_checkpoint(newest)
        found, skipped = latest_checkpoint(out)
        assert found.steps == 256 and len(skipped) == 1, pct
    # a flipped byte in a tensor (the zip's CRC) is caught as well
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0xFF
    open(newest, "wb").write(bytes(flipped))
    assert latest_checkpoint(out)[0].steps == 256
    with open(newest, "wb") as f:
        f.write(data[:len(data) // 3])
    for f in ("run.json", "policy.safetensors", "normalize.json"):
        os.remove(os.path.join(out, f))
    run = train("QuarterCarMR-v0", "ppo", 384, resume=True, **kw)
    assert run["resumed_from"] == 256 and run["timesteps"] == 384


def test_resume_of_a_finished_run_does_nothing(tmp_path, capsys):
    out = str(tmp_path / "run")
    kw = dict(seed=0, out=out, hyperparams=_yaml(tmp_path, "ppo"), eval_freq=10**9,
              eval_episodes=2, checkpoint_freq=128, progress_bar=False, tensorboard=False)
    first = train("QuarterCarMR-v0", "ppo", 256, **kw)
    weights = open(os.path.join(out, "policy.safetensors"), "rb").read()
    again = train("QuarterCarMR-v0", "ppo", 256, resume=True, **kw)
    assert "the run is finished" in capsys.readouterr().out
    assert again == first  # the record, untouched (its wall time too)
    assert open(os.path.join(out, "policy.safetensors"), "rb").read() == weights


def test_one_run_per_directory(tmp_path):
    """A fresh run into a used directory is refused (--resume or --force), --force
    clears the old run first and refuses to clear files a run does not write, and a
    second process training into the directory at the same time is refused."""
    from agents.runs import LOCK_FILE, RunDirectoryError, run_lock
    out = str(tmp_path / "run")
    kw = dict(seed=0, out=out, hyperparams=_yaml(tmp_path, "ppo"), eval_freq=10**9,
              eval_episodes=2, checkpoint_freq=10**9, progress_bar=False, tensorboard=False)
    train("QuarterCarMR-v0", "ppo", 128, **kw)
    with pytest.raises(RunDirectoryError, match="holds a finished run"):
        train("QuarterCarMR-v0", "ppo", 128, **{**kw, "seed": 1})
    with pytest.raises(RunDirectoryError, match="another configuration"):
        train("QuarterCarMR-v0", "ppo", 128, resume=True, **{**kw, "seed": 1})
    run = train("QuarterCarMR-v0", "ppo", 128, force=True, **{**kw, "seed": 1})
    assert run["seed"] == 1 and json.load(open(os.path.join(out, "run.json")))["seed"] == 1
    # a directory with leftovers of an unfinished run (no record): refused too
    os.remove(os.path.join(out, "run.json"))
    with pytest.raises(RunDirectoryError, match="not empty"):
        train("QuarterCarMR-v0", "ppo", 128, **kw)
    # --force never deletes what a run does not write
    (tmp_path / "run" / "notes.txt").write_text("mine")
    with pytest.raises(RunDirectoryError, match="notes.txt"):
        train("QuarterCarMR-v0", "ppo", 128, force=True, **kw)
    assert (tmp_path / "run" / "notes.txt").read_text() == "mine"
    with pytest.raises(ValueError, match="contradict"):
        train("QuarterCarMR-v0", "ppo", 128, force=True, resume=True, **kw)
    # the lock: another process holding it makes this one fail at once, before any work
    other = str(tmp_path / "busy")
    code = ("import sys, time; from agents.runs import run_lock\n"
            "with run_lock(sys.argv[1]):\n    print('held', flush=True); time.sleep(60)")
    holder = subprocess.Popen([sys.executable, "-c", code, other], stdout=subprocess.PIPE,
                              text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(RunDirectoryError, match="in use by another training process"):
            train("QuarterCarMR-v0", "ppo", 128, **{**kw, "out": other})
        with pytest.raises(RunDirectoryError, match="in use"), run_lock(other):
            pass
    finally:
        holder.kill()
        holder.wait()
    with run_lock(other):  # (the kernel released the killed holder's lock)
        assert os.path.exists(os.path.join(other, LOCK_FILE))
    assert not os.path.exists(os.path.join(other, LOCK_FILE))


def test_two_trainings_into_one_directory_at_once(tmp_path):
    """Started together, one of two trainings into one --out wins; the other exits
    non-zero with the lock's error, and the directory holds one run."""
    out = str(tmp_path / "run")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    cmd = [sys.executable, os.path.join(root, "train.py"), "--env", "QuarterCarMR-v0",
           "--timesteps", "256", "--out", out, "--conf-file", _yaml(tmp_path, "ppo"),
           "--no-progress", "--no-eval-table", "--eval-freq", "1000000"]
    procs = [subprocess.Popen(cmd + ["--seed", str(s)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for s in (0, 1)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    codes = sorted(r[0] for r in results)
    assert codes[0] == 0 and codes[1] != 0, results
    loser = next(err for rc, err in results if rc != 0)
    assert "in use by another training process" in loser or "not empty" in loser
    winner = next(s for s, (rc, _) in zip((0, 1), results) if rc == 0)
    assert json.load(open(os.path.join(out, "run.json")))["seed"] == winner


def test_hyperparameters():
    hp = load_hyperparams("ppo", "HalfCarMR-v0")
    kw, settings = sb3_keywords(hp)
    assert settings["normalize"] == {} and settings["n_envs"] == 16 and kw["gamma"] == 0.995
    assert settings["n_timesteps"] == 3_000_000  # the HalfCarMR-v0 block overrides the budget
    assert sb3_keywords(load_hyperparams("ppo", "QuarterCarMR-v0"))[1]["n_timesteps"] == 1e6
    assert kw["policy_kwargs"]["log_std_init"] == -1.5
    with pytest.raises(ValueError, match="unknown algorithm"):
        load_hyperparams("a2c", "HalfCarMR-v0")
    with pytest.raises(ValueError, match="literal"):
        sb3_keywords({"policy_kwargs": "dict(activation_fn=__import__('os'))"})


def test_a_recipes_env_kwargs_become_the_runs_env_keywords(tmp_path):
    """A block's ``env_kwargs`` (the generalist recipes) are the run's env keywords, those
    given on the command line take their place key by key, and they are not
    hyperparameters; a non-mapping is refused."""
    from agents.runs import plan_run
    conf = os.path.join(HYPERPARAMS, "generalist", "ppo.yml")
    plan = plan_run("HalfCarMR-v0", "ppo", hyperparams=conf)
    assert plan.env_kwargs["road"] == "iso:A-D" and plan.env_kwargs["speed"] == [5.0, 35.0]
    assert plan.env_kwargs["observation"] == ["sensors", "speed"]
    assert plan.env_kwargs["reward_weights"] == {"pitch": 0.25}
    assert "env_kwargs" not in plan.hyperparams and plan.timesteps == 3_000_000
    pinned = plan_run("HalfCarMR-v0", "ppo", hyperparams=conf, env_kwargs={"speed": 20.0})
    assert pinned.env_kwargs == {**plan.env_kwargs, "speed": 20.0}
    bad = tmp_path / "bad.yml"
    bad.write_text("default: {n_envs: 2, env_kwargs: [road]}\n")
    with pytest.raises(ValueError, match="env_kwargs must be a mapping"):
        plan_run("HalfCarMR-v0", "ppo", hyperparams=str(bad))


def test_the_generalist_recipes_share_their_conditions():
    """The PPO and SAC generalist recipes train every env id on the same conditions and
    env keywords (each file holds its own copy, as the zoo's format asks)."""
    from agents.config import recipe_env_kwargs
    from suspension_env.envs import ENV_SPECS
    for env_id in ENV_SPECS:
        kw = [recipe_env_kwargs(load_hyperparams(algo, env_id, os.path.join(
            HYPERPARAMS, "generalist", f"{algo}.yml")))[1] for algo in ("ppo", "sac")]
        assert kw[0] == kw[1], env_id
        assert kw[0]["road"] == "iso:A-D" and kw[0]["observation"] == ["sensors", "speed"]
        assert kw[0]["reward_scaling"] == "road" and kw[0]["termination_penalty"] > 0


def test_train_py_help_and_bad_seed(tmp_path):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    r = subprocess.run([sys.executable, os.path.join(root, "train.py"), "--help"],
                       capture_output=True, text=True, check=True)
    assert "--algo" in r.stdout and "--resume" in r.stdout
    with pytest.raises(ValueError, match="seed"):
        train("QuarterCarMR-v0", "ppo", 10, seed=-1, out=str(tmp_path / "x"))


def test_corner_table_runs(tmp_path):
    from agents.tables import corner_table
    out, _ = _train(tmp_path, "ppo", "QuarterCarMR-v0", steps=128)
    text = corner_table(out, seeds=1)
    rows = table_rows(text)
    assert rows[0] == ["corner", "passive a_w", "skyhook a_w", "agent a_w",
                       "agent vs best baseline"]
    assert len(rows) == 1 + 4 and all(r[0].startswith("ms=") for r in rows[1:])


# ----------------------------------------------------------------------- the benchmark
def test_benchmark_tiny_grid_writes_its_files(tmp_path):
    from agents import benchmark
    out, _ = _train(tmp_path, "ppo", "QuarterCarMR-v0", steps=128)
    res = str(tmp_path / "results")
    benchmark.main(["--env", "QuarterCarMR-v0", "--policies", "passive", "skyhook", out,
             "--plants", "nominal", "corners", "--roads", "iso:C", "--speeds", "20",
             "--cells", "--seeds", "1", "--seconds", "1", "--out", res])
    with open(os.path.join(res, "episodes.csv")) as f:
        header = f.readline().strip().split(",")
        lines = f.readlines()
    assert header[:5] == ["policy", "plant", "seed", "road", "speed"]
    # one name per metric: the columns are the env's own episode metrics, and the outcome
    from agents.metrics import METRICS
    assert header[5:] == [*METRICS, "terminated"]
    env = gym.make("FullCarMR-v0", episode_seconds=0.05)  # (a body with pitch and roll)
    env.reset(seed=0)
    done, info = False, {}
    while not done:
        _, _, term, trunc, info = env.step(np.zeros(4))
        done = term or trunc
    episode = set(info["episode_metrics"]) - {"steps", "seconds", "speed", "road"}
    assert episode == set(METRICS)
    assert len(lines) == 3 * 5  # 3 policies x (nominal + 4 corners) x 1 seed
    with open(os.path.join(res, "summary.json")) as f:
        summary = json.load(f)
    passive = [r for r in summary if r["policy"] == "passive"]
    assert all(r["a_w_vs_passive_pct"] == 0.0 for r in passive)
    assert os.path.exists(os.path.join(res, "summary.md"))


def test_the_grid_cells_are_the_same_episodes_for_every_policy():
    """The default grid's extra cells are the bump and the load steps the car has inputs
    for; a cell's road, speed and load replace a policy's own env keywords (an agent
    trained on drawn loads meets the cell's), and a load step the car cannot take, or a
    malformed cell, is refused by name."""
    import baselines
    from agents.protocol import cell_keywords, check_cells, default_cells, parse_cell, run_block
    assert default_cells("QuarterCarMR-v0") == [("bump", 20.0), ("flat+payload", 20.0)]
    assert [c for c, _ in default_cells("FullCarSharp-v0")] == [
        "bump", "flat+payload", "flat+braking"]
    # (left out: a turn rolls the symmetric passive car without heaving it, so its a_w
    # is zero and a change against it undefined)
    nominal = [("nominal", dict(gym.make("FullCarSharp-v0").unwrapped.nominal_params), 3)]
    turn = run_block(lambda env: baselines.make("passive", env), {}, "FullCarSharp-v0",
                     "flat+cornering", 20.0, nominal, 2.0)[0]
    assert turn["roll_acc_rms"] > 1e-3 and turn["a_w"] < 1e-9 * turn["roll_acc_rms"]
    kw = cell_keywords("flat+braking", 20.0, 5.0)
    assert kw["road"] == "flat" and kw["load"].event_kinds == ("braking",)
    assert kw["load"].decel == (6.0, 6.0) and cell_keywords("iso:C", 20.0, 5.0)["load"] is None
    episodes = [("nominal", dict(gym.make("HalfCarMR-v0").unwrapped.nominal_params), 7)]
    def run(own):
        return run_block(lambda env: baselines.make("passive", env), own, "HalfCarMR-v0",
                         "flat+braking", 20.0, episodes, 2.0)
    plain = run({})
    assert plain == run({"road": "iso:D", "speed": 5.0, "load": {"events": 3},
                         "randomize": True, "episode_seconds": 9.0})
    assert plain[0]["pitch_acc_rms"] > 0  # (the braking moment pitches the body)
    assert plain[0]["pitch_acc_rms"] != run_block(
        lambda env: baselines.make("passive", env), {}, "HalfCarMR-v0", "flat", 20.0,
        episodes, 2.0)[0]["pitch_acc_rms"]
    with pytest.raises(ValueError, match="no T_pitch input"):
        check_cells("QuarterCarMR-v0", [("flat+braking", 20.0)])
    with pytest.raises(ValueError, match="load steps"):
        check_cells("HalfCarMR-v0", [("flat+jump", 20.0)])
    from agents.protocol import benchmark
    with pytest.raises(ValueError, match="end before the load steps"):
        benchmark("HalfCarMR-v0", ["passive"], cells=[("flat+braking", 20.0)], seconds=1.0)
    assert parse_cell("flat+braking@20") == ("flat+braking", 20.0)
    with pytest.raises(ValueError, match="ROAD@SPEED"):
        parse_cell("bump")


def test_every_metric_has_one_column_header_with_its_unit():
    """The tables show each metric under one header (``agents.metrics.COLUMNS``): every
    episode metric and the outcome have one, no two share it, a header with a unit names
    the unit the value is scaled to, and a metric the car lacks shows as "-"."""
    from agents.metrics import COLUMNS, METRICS, OUTCOME, UNITS, cell, header
    assert set(COLUMNS) == {*METRICS, OUTCOME}
    headers = [header(k) for k in COLUMNS]
    assert len(set(headers)) == len(headers)
    shown = {"m/s^2": 1.0, "rad/s^2": 1.0, "m/s^1.75": 1.0, "N": 1.0, "W": 1.0, "mm": 1e-3,
             "% of steps": 1e-2}
    for k in METRICS:
        unit = header(k).rpartition("[")[2].rstrip("]") if "[" in header(k) else None
        if UNITS[k] == "1":
            assert unit in (None, "% of steps"), k
        else:
            assert unit is not None, f"{k}: its header names no unit"
        if unit is not None:  # (the factor takes the env's unit to the one shown)
            assert COLUMNS[k].scale * shown[unit] == pytest.approx(1.0), k
    assert cell("travel_peak", 0.0123) == "12.3" and cell("pitch_acc_rms", float("nan")) == "-"
    assert cell("working_space_exceed_fraction", 0.0125) == "1.25"


def test_the_grid_bar_by_hand():
    """Per configuration (its seeds pooled) and cell: beat the best sensor-level baseline
    on mean a_w, the side conditions within 10 % of that baseline's, and the gap to the
    best privileged one."""
    from agents.stats import grid_bar

    def row(policy, road, a_w, ws=0.0, term=False, tire=0.2):
        return {"policy": policy, "road": road, "speed": 20.0, "a_w": a_w,
                "working_space_exceed_fraction": ws, "terminated": term,
                "dynamic_tire_load_ratio": tire}
    rows = [row("lqg", "iso:B", 1.0), row("lqg", "iso:D", 2.0, ws=0.1),
            row("skyhook", "iso:B", 1.1), row("skyhook", "iso:D", 1.9, ws=0.0),
            row("lqr", "iso:B", 0.8), row("lqr", "iso:D", 1.5),
            row("gen-s0", "iso:B", 0.9), row("gen-s1", "iso:B", 0.95),  # mean 0.925
            row("gen-s0", "iso:D", 1.8, ws=0.01), row("gen-s1", "iso:D", 1.8, ws=0.0, tire=0.3)]
    out = {c["road"]: c for c in grid_bar(rows, ["gen-s0", "gen-s1"], ["lqg", "skyhook"],
                                          ["lqr"])}
    assert set(out) == {"iso:B", "iso:D"} and {c["policy"] for c in out.values()} == {"gen"}
    b, d = out["iso:B"], out["iso:D"]
    assert b["best_baseline"] == "lqg" and b["a_w"] == pytest.approx(0.925)
    assert b["vs_best_pct"] == pytest.approx(-7.5) and b["met"]
    assert b["best_privileged"] == "lqr" and b["vs_privileged_pct"] == pytest.approx(15.625)
    # at D the best sensor-level baseline is skyhook (no working-space excess): the agent's
    # 0.005 is above 1.1 x 0, and its tire load 0.25 above 1.1 x 0.2
    assert d["best_baseline"] == "skyhook" and d["beats_best"] and not d["met"]
    assert d["side_metrics_worse"] == ["working_space_exceed_fraction",
                                       "dynamic_tire_load_ratio"]


def test_benchmark_on_a_tiny_grid_writes_every_cell(tmp_path):
    """Over roads x speeds and the extra cells (the bump, a load step) the benchmark
    writes the grid's aggregate: every cell for every policy, their mean (the mean of the
    summary's per-cell rows, each over a single plant here) and the worst cell."""
    from agents import benchmark
    res = str(tmp_path / "grid")
    out = benchmark.main(["--env", "QuarterCarMR-v0", "--policies", "passive", "skyhook",
                          "--plants", "nominal", "--roads", "iso:B", "iso:C", "--speeds",
                          "10", "20", "--cells", "bump@20", "flat+payload@20", "--seeds", "1",
                          "--seconds", "1.5", "--out", res])
    with open(os.path.join(res, "grid.json")) as f:
        grid = {g["policy"]: g for g in json.load(f)}
    cells = {(c["road"], c["speed"]) for c in grid["skyhook"]["cells"]}
    assert cells == {("iso:B", 10.0), ("iso:B", 20.0), ("iso:C", 10.0), ("iso:C", 20.0),
                     ("bump", 20.0), ("flat+payload", 20.0)}
    rows = [r for r in out["summary"] if r["policy"] == "skyhook"]
    assert grid["skyhook"]["mean_change_pct"] == pytest.approx(
        np.mean([r["a_w_vs_passive_pct"] for r in rows]))
    assert grid["skyhook"]["worst_cell"]["a_w_change_pct"] == pytest.approx(
        max(r["a_w_vs_passive_pct"] for r in rows))
    assert grid["passive"]["mean_change_pct"] == 0.0
    with open(os.path.join(res, "grid.md")) as f:
        assert [r[:2] for r in table_rows(f.read())[1:]] == [["passive", "6"], ["skyhook", "6"]]
    # with an agent and a privileged baseline: the grid bar per cell
    agent, _ = _train(tmp_path, "ppo", "QuarterCarMR-v0", steps=128)
    res2 = str(tmp_path / "grid2")
    out = benchmark.main(["--env", "QuarterCarMR-v0", "--policies", "passive", "skyhook",
                          "lqr", agent, "--plants", "nominal", "--roads", "iso:C",
                          "--speeds", "10", "20", "--cells", "--seeds", "1", "--seconds",
                          "1", "--out", res2])
    with open(os.path.join(res2, "grid_bar.json")) as f:
        cells = json.load(f)
    assert cells == out["grid_bar"] and len(cells) == 2
    assert all(c["best_baseline"] in ("passive", "skyhook") and c["best_privileged"] == "lqr"
               for c in cells)
    assert os.path.exists(os.path.join(res2, "grid_bar.md"))


def test_benchmark_episodes_equal_single_env_rollouts():
    """The batched run gives each policy the same episode as a single env with the same
    seed and plant (so every policy sees identical episodes)."""
    import baselines
    from agents import protocol
    env_id = "QuarterCarMR-v0"
    plants = protocol.plant_set(env_id, ["corners"])[:2]
    episodes = [(label, p, 7 + k) for k, (label, p) in enumerate(plants)]
    for name in ("passive", "skyhook", "lqg"):
        _, make, kw = protocol.resolve_policy(name, env_id)
        rows = protocol.run_block(make, kw, env_id, "iso:C", 20.0, episodes, 2.0)
        env = gym.make(env_id, road="iso:C", speed=20.0, episode_seconds=2.0,
                       randomize=False, **kw)
        pol = baselines.make(name, env)
        for (label, p, seed), row in zip(episodes, rows):
            ref = baselines.rollout(pol, env, seed=seed, options={"params": p})["metrics"]
            assert row["a_w"] == pytest.approx(ref["a_w"], rel=1e-9), (name, label)


def test_benchmark_bad_input():
    from agents import protocol
    with pytest.raises(ValueError, match="random:N"):
        protocol.plant_set("HalfCarMR-v0", ["random:x"])
    with pytest.raises(ValueError, match="unknown plant set"):
        protocol.plant_set("HalfCarMR-v0", ["edges"])
    with pytest.raises(ValueError, match="neither a run directory nor a baseline"):
        protocol.resolve_policy("qft", "QuarterCarMR-v0")
    import time
    t0 = time.perf_counter()  # (refused before the passive episodes of a long grid run)
    with pytest.raises(ValueError, match="'skyhook' is neither"):
        protocol.benchmark("QuarterCarMotor-v0", ["passive", "skyhook"], seconds=600.0)
    assert time.perf_counter() - t0 < 5.0


def _pretrained_dirs():
    root = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        "agents", "pretrained")
    if not os.path.isdir(root):
        return []
    return sorted(os.path.join(root, e, r) for e in os.listdir(root)
                  if os.path.isdir(os.path.join(root, e))
                  for r in os.listdir(os.path.join(root, e))
                  if os.path.exists(os.path.join(root, e, r, "run.json")))


@pytest.mark.parametrize("path", _pretrained_dirs(), ids=os.path.basename)
def test_pretrained_agent_loads_and_runs(path):
    """Every committed agent loads, matches its env and runs an episode, on its own
    conditions and at a drawn road and speed (its score is the benchmark's business,
    not a unit test's)."""
    from baselines import rollout
    agent = load_policy(path)
    assert os.path.basename(os.path.dirname(path)) == agent.env_id
    # the record a result needs: the exact command, seed, steps and wall time
    assert agent.run["command"].startswith("train.py ") and agent.run["wall_seconds"] > 0
    assert f"--seed {agent.run['seed']}" in agent.run["command"]
    assert agent.run["timesteps"] > 0 and agent.which == agent.run.get("selected", "final")
    assert sum(os.path.getsize(os.path.join(dp, f)) for dp, _, fs in os.walk(path)
               for f in fs) < 2 * 1024 * 1024
    env = gym.make(agent.env_id, episode_seconds=2.0, **agent.env_kwargs)
    r = rollout(agent, env, seed=0)
    assert 0 < r["steps"] <= int(round(2.0 / env.unwrapped.control_dt))
    drawn = gym.make(agent.env_id, **{**agent.env_kwargs, "episode_seconds": 1.0,
                                      "road": "iso:A-D", "speed": (5.0, 35.0)})
    _, info = drawn.reset(seed=3)
    assert info["road"] in ("iso:A", "iso:B", "iso:C", "iso:D")
    assert 5.0 <= info["speed"] <= 35.0
    assert rollout(agent, drawn, seed=3)["steps"] > 0


# ------------------------------------------------- command-line overrides and the search
def test_key_values_parse_literals_and_refuse_bad_items():
    from agents.cli import key_values
    kv = key_values(["n_envs:4", "learning_rate:1e-4", "reward_weights:{'pitch': 1.0}",
                     "policy_kwargs:dict(log_std_init=-2)", "name:x"], "--hyperparams")
    assert kv == {"n_envs": 4, "learning_rate": 1e-4, "reward_weights": {"pitch": 1.0},
                  "policy_kwargs": "dict(log_std_init=-2)", "name": "x"}
    with pytest.raises(ValueError, match="--env-kwargs: 'preview' is not KEY:VALUE"):
        key_values(["preview"], "--env-kwargs")


def test_train_cli_refuses_sweep_options_without_ray():
    from agents.cli import main
    for argv in (["--env", "QuarterCarMR-v0", "FullCarMR-v0"], ["--algo", "ppo", "sac"],
                 ["--seeds", "0", "1"], ["--address", "10.0.0.1:6379"]):
        with pytest.raises(SystemExit, match="need --ray"):
            main(argv)


def test_train_cli_overrides_and_env_kwargs_reach_the_agent(tmp_path):
    from agents.cli import main
    out = str(tmp_path / "run")
    main(["--env", "QuarterCarMR-v0", "--timesteps", "128", "--out", out, "--conf-file",
          _yaml(tmp_path, "ppo"), "--hyperparams", "n_steps:32", "batch_size:32",
          "--env-kwargs", "preview:3", "--no-progress", "--no-eval-table",
          "--eval-freq", "64", "--eval-episodes", "2", "--checkpoint-freq", "1000000",
          "--select"])
    with open(os.path.join(out, "run.json")) as f:
        run = json.load(f)
    assert run["hyperparams"]["n_steps"] == 32 and run["env_kwargs"] == {"preview": 3}
    assert run["selected"] in ("final", "best")  # --select scored both on validation seeds
    assert set(run["validation"]["scores"]) == {"final", "best"}
    agent = load_policy(out)
    env = gym.make("QuarterCarMR-v0", **agent.env_kwargs)
    assert agent.network.observation_space.shape == env.observation_space.shape
    assert env.observation_space.shape[0] == gym.make("QuarterCarMR-v0").observation_space \
        .shape[0] + 3


# ------------------------------------------------------ aggregates and the bar, by hand
def _rows(values, policy, plants="ABCD", seeds=(0, 1), **extra):
    return [{"policy": policy, "road": "iso:C", "speed": 20.0, "plant": p, "seed": s,
             "a_w": values[i], "pitch_acc_rms": extra.get("pitch", [1.0] * 4)[i],
             "roll_acc_rms": float("nan"), "working_space_exceed_fraction": 0.0,
             "dynamic_tire_load_ratio": 0.3} for i, p in enumerate(plants) for s in seeds]


def test_aggregate_is_the_interquartile_mean_over_seeds_and_plants():
    from scipy.stats import trim_mean

    from agents import stats, tables
    rows = _rows([1.0] * 4, "passive") + _rows([0.8, 0.9, 0.7, 1.1], "ppo-s0") + \
        _rows([0.85, 0.75, 0.95, 0.6], "ppo-s1") + _rows([0.5] * 4, "skyhook")
    assert stats.seed_groups([r["policy"] for r in rows]) == {"ppo": ["ppo-s0", "ppo-s1"]}
    (agg,) = stats.aggregate(rows, reps=200)
    changes = 100 * (np.array([0.8, 0.9, 0.7, 1.1, 0.85, 0.75, 0.95, 0.6]) - 1)
    assert agg["a_w_change_pct"] == pytest.approx(trim_mean(changes, 0.25))
    assert agg["ci95_low"] <= agg["a_w_change_pct"] <= agg["ci95_high"]
    assert agg["per_seed_pct"] == pytest.approx([-12.5, -21.25])
    assert table_rows(tables.aggregate_markdown([agg]))[1][:4] == ["ppo", "iso:C", "20",
                                                                    "2 x 4"]


def test_the_grid_aggregate_is_the_mean_of_its_cells_with_the_worst_cell_named():
    """Over a grid of (road, speed) cells: a configuration's mean change is the mean of
    its per-cell changes (each the paired change at every plant, averaged over road
    seeds, plants and training seeds), its worst cell the one of the largest change, and
    its IQM the interquartile mean over (training seed x cell x plant)."""
    from scipy.stats import trim_mean

    from agents import stats

    def cell(values, policy, road, speed):
        return [{**r, "road": road, "speed": speed} for r in _rows(values, policy)]
    grid = {("iso:B", 10.0): ([0.7, 0.8, 0.9, 0.6], [0.75, 0.7, 0.8, 0.65]),
            ("iso:C", 20.0): ([0.8, 0.9, 0.7, 1.1], [0.85, 0.75, 0.95, 0.6]),
            ("iso:D", 30.0): ([0.95, 1.0, 0.9, 1.05], [0.9, 1.1, 1.0, 0.95])}
    rows = []
    for (road, speed), (s0, s1) in grid.items():
        rows += (cell([1.0] * 4, "passive", road, speed) + cell(s0, "ppo-s0", road, speed)
                 + cell(s1, "ppo-s1", road, speed) + cell([0.8] * 4, "lqr", road, speed))
    rows += cell([0.5] * 4, "lqr", "iso:E", 30.0)  # (a cell the reference never ran)
    aggs = {a["policy"]: a for a in stats.grid_aggregate(rows, reps=200)}
    assert set(aggs) == {"ppo", "lqr", "passive"}
    ppo = aggs["ppo"]
    per_cell = [100 * (np.mean(s0 + s1) - 1) for s0, s1 in grid.values()]
    assert [c["a_w_change_pct"] for c in ppo["cells"]] == pytest.approx(per_cell)
    assert ppo["mean_change_pct"] == pytest.approx(np.mean(per_cell))
    assert ppo["worst_cell"] == {"road": "iso:D", "speed": 30.0,
                                 "a_w_change_pct": pytest.approx(max(per_cell))}
    every = 100 * (np.array([v for s0, s1 in grid.values() for v in s0 + s1]) - 1)
    assert ppo["statistic"] == "IQM" and ppo["a_w_change_pct"] == pytest.approx(
        trim_mean(every, 0.25))
    assert ppo["ci95_low"] <= ppo["a_w_change_pct"] <= ppo["ci95_high"]
    lqr = aggs["lqr"]  # (a single run: the mean and its t-interval)
    assert lqr["statistic"] == "mean" and lqr["a_w_change_pct"] == pytest.approx(-20.0)
    assert lqr["mean_change_pct"] == pytest.approx(-20.0)
    assert [c["road"] for c in lqr["cells"]] == ["iso:B", "iso:C", "iso:D"]


def test_bar_check_needs_a_win_at_every_plant_and_side_metrics_within_ten_percent():
    from agents import stats, tables
    rows = (_rows([1.0, 1.0, 1.0, 1.0], "passive") + _rows([0.8, 0.8, 0.8, 0.8], "lqr")
            + _rows([0.7, 0.9, 0.7, 0.7], "agent", pitch=[1.0, 1.0, 1.2, 1.09]))
    checks = {c["plant"]: c for c in stats.bar_check(rows, ["agent"], ["passive", "lqr"])}
    assert checks["A"]["beats_all"] and not checks["A"]["side_metrics_worse"]
    assert not checks["B"]["beats_all"] and checks["B"]["best_baseline"] == "lqr"
    assert checks["C"]["side_metrics_worse"] == ["pitch_acc_rms"]
    assert checks["D"]["beats_all"] and not checks["D"]["side_metrics_worse"]
    assert table_rows(tables.bar_markdown(list(checks.values())))[1] == [
        "agent", "iso:C", "20", "lqr", "-12.5 to +12.5 %", "3 of 4", "3 of 4 (pitch_acc_rms)",
        "2 of 4"]


def test_rl_zoo3_trains_with_our_yaml(tmp_path):
    """``python -m rl_zoo3.train --gym-packages suspension_env -conf agents/hyperparams/
    ppo.yml`` works: the YAML is in the zoo's format and the ids register on import."""
    pytest.importorskip("rl_zoo3")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    subprocess.run([sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env",
                    "QuarterCarMR-v0", "--gym-packages", "suspension_env", "-conf",
                    os.path.join(root, "agents", "hyperparams", "ppo.yml"), "-n", "256",
                    "--eval-freq", "-1", "--log-folder", str(tmp_path), "-params",
                    "n_envs:2", "n_steps:128", "batch_size:128", "n_epochs:1"],
                   check=True, capture_output=True, text=True, cwd=tmp_path,
                   env={**os.environ, "OMP_NUM_THREADS": "1"})
    exp = tmp_path / "ppo" / "QuarterCarMR-v0_1"
    assert os.path.exists(exp / "QuarterCarMR-v0.zip")
    # and load_policy reads the zoo's own experiment (its args.yml names the env with
    # the zoo's EnvironmentName tag) without running its files' code, with the same
    # actions as the zoo's loader (the zoo normalises: its pickled statistics are read
    # as data)
    from rl_zoo3.utils import ALGOS
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
    agent = load_policy(str(exp))
    assert agent.env_id == "QuarterCarMR-v0" and agent.normalizer is not None
    env = gym.make("QuarterCarMR-v0")
    obs, _ = env.reset(seed=0)
    vn = VecNormalize.load(str(exp / "QuarterCarMR-v0" / "vecnormalize.pkl"),
                           DummyVecEnv([lambda: gym.make("QuarterCarMR-v0")]))
    model = ALGOS["ppo"].load(str(exp / "QuarterCarMR-v0.zip"), device="cpu")
    np.testing.assert_allclose(agent.predict(obs)[0],
                               model.predict(vn.normalize_obs(obs), deterministic=True)[0],
                               atol=1e-6)


def test_recurrent_agent_keeps_its_state_in_batched_and_single_episodes(tmp_path):
    """A RecurrentPPO agent's LSTM state is carried step to step by the benchmark's
    batched episodes and by ``baselines.rollout`` alike (equal results), and it matters
    (an agent whose state is reset every step acts differently)."""
    import baselines
    from agents import protocol
    env_id = "QuarterCarMR-v0"
    out, _ = _train(tmp_path, "ppo_lstm", env_id, steps=128)
    agent = load_policy(out)
    plants = protocol.plant_set(env_id, ["corners"])[:2]
    episodes = [(label, p, 11 + k) for k, (label, p) in enumerate(plants)]
    rows = protocol.run_block(lambda env: agent, {}, env_id, "iso:C", 20.0, episodes, 1.0)
    env = gym.make(env_id, road="iso:C", speed=20.0, episode_seconds=1.0, randomize=False)
    for (label, p, seed), row in zip(episodes, rows):
        ref = baselines.rollout(agent, env, seed=seed, options={"params": p})
        assert row["a_w"] == pytest.approx(ref["metrics"]["a_w"], rel=1e-6), label
    obs, _ = env.reset(seed=3)
    a1, state = agent.predict(obs, episode_start=np.array([True]))
    a2, _ = agent.predict(obs, state=state, episode_start=np.array([False]))
    assert not np.array_equal(a1, a2)


def _script(name):
    import importlib.util
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    spec = importlib.util.spec_from_file_location(name, os.path.join(root, "benchmarks",
                                                                     f"{name}.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_time_to_bar_scores_every_checkpoint(tmp_path, capsys):
    out = str(tmp_path / "run")
    train("QuarterCarMR-v0", "ppo", 256, seed=0, out=out, hyperparams=_yaml(tmp_path, "ppo"),
          eval_freq=10**9, eval_episodes=2, checkpoint_freq=128, progress_bar=False,
          tensorboard=False)
    doc = tmp_path / "doc.md"
    doc.write_text("a\n<!-- time_to_bar -->\n<!-- time_to_bar -->\nb\n")
    _script("time_to_bar").main([out, "--baselines", "passive", "skyhook", "--seeds", "1",
                                 "--seconds", "1", "--write", str(doc)])
    text = doc.read_text()
    assert [r[0] for r in table_rows(text)[1:]] == ["128", "256"] and text.endswith("b\n")
    # a damaged checkpoint is reported and skipped, the others still scored
    ckpt = os.path.join(out, "checkpoints", "ckpt_000000000128.zip")
    data = open(ckpt, "rb").read()
    open(ckpt, "wb").write(data[:len(data) // 2])
    capsys.readouterr()  # (what the first call printed)
    _script("time_to_bar").main([out, "--baselines", "passive", "--seeds", "1",
                                 "--seconds", "1"])
    printed = capsys.readouterr().out
    assert "skipped: checkpoint" in printed and [r[0] for r in table_rows(printed)[1:]] == ["256"]
    # on the grid: every checkpoint's change over the cells against the baselines' levels
    open(ckpt, "wb").write(data)
    text = _script("time_to_bar").main([out, "--baselines", "passive", "skyhook", "--seeds",
                                        "1", "--seconds", "1", "--roads", "iso:C",
                                        "--speeds", "10", "20"])
    assert "the grid of 2 cells" in text and "skyhook" in text
    assert "1 test seed x 1 s per corner" in text
    assert [r[0] for r in table_rows(text)[1:]] == ["128", "256"]
    assert ("First checkpoint below skyhook" in text) != ("No checkpoint gets below" in text)


def test_results_table_active_bar_counts_by_hand():
    mod = _script("results_table")
    rows = [{"policy": p, "plant": c, "a_w": a} for p, c, a in (
        ("lqr", "A", 1.0), ("lqg", "A", 1.1), ("x-s0", "A", 1.04),  # both
        ("lqr", "B", 1.0), ("lqg", "B", 1.02), ("x-s0", "B", 1.03),  # within 5 % only
        ("lqr", "C", 1.0), ("lqg", "C", 1.2), ("x-s0", "C", 1.1))]  # beats lqg only
    assert mod.active_bar(rows, ["x-s0"]) == ("beats lqg at 2, within 5 % of lqr at 2, "
                                               "both at 1 of 3 (seed, corner)")
    assert mod.seeds_for("QuarterCarMotor-v0", 5) == 1  # 128 corners
    assert mod.seeds_for("HalfCarMR-v0", 8) == 8 and mod.seeds_for("FullCarMR-v0", 8) == 4


def test_linear_schedules_as_rl_zoo_writes_them(tmp_path):
    """``learning_rate: lin_1e-3`` (rl-zoo's notation) is a schedule from 1e-3 at the
    start to 0 at the end, and a model trained with it saves and loads."""
    kw, _ = sb3_keywords({"learning_rate": "lin_1e-3", "clip_range": "lin_0.2",
                          "gamma": 0.99})
    assert kw["learning_rate"](1.0) == pytest.approx(1e-3)
    assert kw["learning_rate"](0.25) == pytest.approx(2.5e-4)
    assert kw["clip_range"](0.5) == pytest.approx(0.1) and kw["gamma"] == 0.99
    with pytest.raises(ValueError, match="learning_rate: 'lin_x' is not lin_<number>"):
        sb3_keywords({"learning_rate": "lin_x"})
    out, run = _train(tmp_path, "ppo", "QuarterCarMR-v0", steps=128,
                      overrides={"learning_rate": "lin_1e-3"})
    assert run["hyperparams"]["learning_rate"] == "lin_1e-3"  # (recorded as a literal)
    assert sb3_keywords(load_policy(out).run["hyperparams"])[0]["learning_rate"](0.5) == \
        pytest.approx(5e-4)


def test_a_run_spec_is_its_train_py_command_line():
    """``RunSpec.argv`` and ``train.py``'s parser are one definition read two ways: every
    field survives the round trip, so a run record's command remakes the same run."""
    from agents.cli import parser, spec_from_args
    from agents.runs import RunSpec
    specs = [RunSpec("QuarterCarMR-v0", "ppo", "runs/a"),
             RunSpec("HalfCarMR-v0", "sac", "runs/b c", 7, 12_345, 4, "my conf.yml",
                     {"learning_rate": 1e-4, "policy_kwargs": "dict(log_std_init=-2)"},
                     {"preview": 10, "reward_weights": {"pitch": 0.25}}, 1000, 3, 2000,
                     False, "label", True)]
    for spec in specs:
        args = parser().parse_args(spec.argv())
        assert spec_from_args(args, args.env[0], args.algo[0], args.seed, args.out) == spec
    assert specs[1].command().startswith("train.py --env HalfCarMR-v0 --algo sac --seed 7 "
                                         "--out 'runs/b c'")
    with pytest.raises(ValueError, match="eval_freq must be a whole number"):
        RunSpec("QuarterCarMR-v0", "ppo", "x", eval_freq=0)
    with pytest.raises(ValueError, match="seed must be below 500"):
        RunSpec("QuarterCarMR-v0", "ppo", "x", seed=500).plan()


def test_the_seed_streams_are_disjoint():
    from agents import seeds
    last_eval = seeds.eval_seed(seeds.MAX_TRAINING_SEED - 1, seeds.SEED_SPACING - 1)
    assert seeds.train_seed(seeds.MAX_TRAINING_SEED - 1, seeds.SEED_SPACING - 1) \
        < seeds.EVAL_SEED_BASE
    assert last_eval < seeds.VALIDATION_SEED_BASE < seeds.TEST_SEED_BASE


def _tensorboard(folder: str):
    """Every event file under ``folder``, loaded (scalars and text summaries)."""
    import glob

    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    found = []
    for path in sorted(glob.glob(os.path.join(folder, "**", "events.out.tfevents.*"),
                                 recursive=True)):
        acc = EventAccumulator(path, size_guidance={"scalars": 0, "tensors": 0})
        acc.Reload()
        found.append(acc)
    return found


def test_tensorboard_has_the_episode_metrics_and_the_closing_table(tmp_path):
    """Training and evaluation episodes' physical metrics reach TensorBoard under the
    env's names (read back from the event files), the evaluation's being the mean over
    exactly the episodes it counted, and train.py's closing table is a text summary."""
    from agents.cli import main
    from agents.metrics import METRICS
    out = str(tmp_path / "run")
    # 0.3-s episodes (30 steps): 640 steps on 2 cars end ~20 training episodes; an
    # evaluation every 128 steps of 2 episodes
    main(["--env", "QuarterCarMR-v0", "--timesteps", "640", "--out", out,
          "--conf-file", _yaml(tmp_path, "ppo"), "--env-kwargs", "episode_seconds:0.3",
          "--eval-freq", "128", "--eval-episodes", "2", "--checkpoint-freq", "1000000",
          "--no-progress"])
    scalars, texts = {}, {}
    for acc in _tensorboard(os.path.join(out, "tb")):
        for tag in acc.Tags()["scalars"]:
            scalars[tag] = [e.value for e in acc.Scalars(tag)]
        for tag in acc.Tags()["tensors"]:
            texts[tag] = acc.Tensors(tag)[-1].tensor_proto.string_val[0].decode()
    quarter_car = set(METRICS) - {"pitch_acc_rms", "roll_acc_rms"}  # (a body of heave only)
    for prefix in ("episode", "eval"):
        for name in quarter_car | {"terminated"}:
            values = scalars.get(f"{prefix}/{name}")
            assert values and np.all(np.isfinite(values)), (prefix, name)
        assert f"{prefix}/pitch_acc_rms" not in scalars
        assert all(v > 0 for v in scalars[f"{prefix}/a_w"])
    # one eval/ point per evaluation, beside SB3's own eval/mean_reward
    with np.load(os.path.join(out, "eval", "evaluations.npz")) as data:
        evaluations = len(data["timesteps"])
    assert len(scalars["eval/a_w"]) == len(scalars["eval/mean_reward"]) == evaluations
    closing = texts["closing_table/text_summary"]
    assert table_rows(closing)[0][:2] == ["corner", "passive a_w"] and "agent a_w" in closing


def test_record_episode_logs_each_metric_once_per_episode_at_its_worst_corner():
    from stable_baselines3.common.logger import configure

    from agents.episode_logging import record_episode
    logger = configure(None, [])
    eps = [{"episode_metrics": {"a_w": 1.0, "travel_rms": np.array([0.01, 0.03])}},
           {"episode_metrics": {"a_w": 2.0, "travel_rms": np.array([0.02, 0.01])},
            "termination": "bump stop"},
           {}]  # (a step that ended no episode)
    assert [record_episode(logger, "eval", info) for info in eps] == [True, True, False]
    values = logger.name_to_value
    assert values["eval/a_w"] == pytest.approx(1.5)
    assert values["eval/travel_rms"] == pytest.approx(0.025)  # (0.03 and 0.02, worst)
    assert values["eval/terminated"] == pytest.approx(0.5)
    assert "eval/pitch_acc_rms" not in values  # (nan: the car has none)


def test_learning_curves_of_ppo_and_sac_on_a_tiny_grid(tmp_path):
    """``reports.learning``: every checkpoint of a PPO and a SAC run scored over two cells
    against passive, in order of steps with prorated wall times, the figure drawn
    headless with both algorithms, and the table's first-below column read from the
    curves."""
    from agents.curves import first_below
    from reports import learning
    runs = []
    for algo in ("ppo", "sac"):
        out = str(tmp_path / algo)
        train("QuarterCarMR-v0", algo, 256, seed=1, out=out, hyperparams=_yaml(tmp_path, algo),
              eval_freq=10**9, eval_episodes=2, checkpoint_freq=128, progress_bar=False,
              tensorboard=False)
        runs.append(out)
    res = learning.main(["--runs", *runs, "--baselines", "skyhook", "--roads", "iso:C",
                         "--speeds", "10", "20", "--seeds", "1", "--seconds", "1", "--out",
                         str(tmp_path / "lc")])
    assert len(res["runs"]) == 2 and set(res["baselines"]) == {"skyhook"}
    for run in res["runs"].values():
        steps = [p["steps"] for p in run["curve"]]
        assert steps == sorted(steps) and len(steps) >= 2
        assert all(np.isfinite(p["a_w_change_pct"]) and p["wall_s"] > 0 for p in run["curve"])
    assert {r["algo"] for r in res["runs"].values()} == {"ppo", "sac"}
    assert os.path.getsize(res["figure"]) > 10_000
    curve = [{"steps": 1, "wall_s": 1.0, "a_w_change_pct": 2.0},
             {"steps": 2, "wall_s": 2.0, "a_w_change_pct": -9.0}]
    assert first_below(curve, -5.0)["steps"] == 2 and first_below(curve, -10.0) is None
    with pytest.raises(SystemExit, match="one env"):
        learning.main(["--runs", runs[0], os.path.join(
            os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "agents",
            "pretrained", "HalfCarMR-v0", "ppo-c20-s0")])
