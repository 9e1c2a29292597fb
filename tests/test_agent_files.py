"""Agent files are data: loading a shared run directory never runs code from it, every
committed agent loads without pickle, and bad input is refused before any work."""

import io
import json
import os
import pickle
import shutil
import sys
import zipfile

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("safetensors")
gym = pytest.importorskip("gymnasium")

import suspension_env  # noqa: E402,F401
from agents import load_policy  # noqa: E402
from agents.runs import LegacyRunError, RunDirectoryError  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PRETRAINED = os.path.join(ROOT, "agents", "pretrained")
QUICKCAR = os.path.join(PRETRAINED, "QuarterCarMR-v0", "ppo-c20-s0")


def _pretrained_dirs():
    return sorted(os.path.join(PRETRAINED, e, r) for e in os.listdir(PRETRAINED)
                  if os.path.isdir(os.path.join(PRETRAINED, e))
                  for r in os.listdir(os.path.join(PRETRAINED, e))
                  if os.path.exists(os.path.join(PRETRAINED, e, r, "run.json")))


class _Payload:
    """Unpickling this runs ``os.system`` (what an attacker's file would do)."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _legacy_copy(tmp_path):
    """A run directory in the old format: the converted agent with SB3's files back."""
    d = tmp_path / "shared"
    shutil.copytree(QUICKCAR, d)
    return d


def test_a_pickled_vecnormalize_payload_is_never_unpickled(tmp_path):
    marker = tmp_path / "pwned-vecnormalize"
    d = _legacy_copy(tmp_path)
    (d / "vecnormalize.pkl").write_bytes(pickle.dumps(_Payload(marker)))
    with pytest.raises(LegacyRunError, match="agents.convert"):
        load_policy(str(d))
    from agents import benchmark
    with pytest.raises(LegacyRunError):
        benchmark.main(["--env", "QuarterCarMR-v0", "--policies", "passive", str(d), "--seeds",
                 "1", "--seconds", "1", "--plants", "nominal", "--out",
                 str(tmp_path / "res")])
    assert not marker.exists()
    # sanity: the payload is real (it does run when unpickled)
    pickle.loads((d / "vecnormalize.pkl").read_bytes())
    assert marker.exists()


def test_a_cloudpickled_model_zip_entry_is_never_deserialised(tmp_path):
    """SB3's ``model.zip`` keeps cloudpickled objects in its ``data`` JSON
    (``:serialized:``, base64); such a file in a shared directory is refused unread."""
    import base64

    import cloudpickle
    marker = tmp_path / "pwned-model"
    d = _legacy_copy(tmp_path)
    data = {"policy_class": {":type:": "<class 'abc.ABCMeta'>", ":serialized:":
                             base64.b64encode(cloudpickle.dumps(_Payload(marker))).decode()}}
    with zipfile.ZipFile(d / "model.zip", "w") as z:
        z.writestr("data", json.dumps(data))
    with pytest.raises(LegacyRunError, match="pickle format"):
        load_policy(str(d))
    assert not marker.exists()


def test_code_in_the_record_or_the_weights_is_never_run(tmp_path):
    """Three more routes, refused: ``policy_kwargs`` in ``run.json`` that call code
    (the record is parsed as literals), a ``policy.safetensors`` that is really a pickle
    (safetensors has no code path), and a checkpoint whose tensors are a pickle payload
    (``torch.load(weights_only=True)``)."""
    marker = tmp_path / "pwned"
    d = tmp_path / "agent"
    shutil.copytree(QUICKCAR, d)
    run = json.loads((d / "run.json").read_text())
    run["hyperparams"]["policy_kwargs"] = f"dict(x=__import__('os').system('touch {marker}'))"
    (d / "run.json").write_text(json.dumps(run))
    with pytest.raises(ValueError, match="literal"):
        load_policy(str(d))
    run["hyperparams"]["policy_kwargs"] = "dict(features_extractor_class='os.system')"
    (d / "run.json").write_text(json.dumps(run))
    with pytest.raises(ValueError, match="not allowed"):
        load_policy(str(d))
    shutil.copy(os.path.join(QUICKCAR, "run.json"), d / "run.json")
    (d / "policy.safetensors").write_bytes(pickle.dumps(_Payload(marker)))
    with pytest.raises(Exception):  # noqa: B017 (safetensors' own error: not a header)
        load_policy(str(d), which="final")
    # a checkpoint whose parameters are a pickle payload
    from agents.runs import CHECKPOINT_META, PARAMETERS_MEMBER, read_checkpoint
    ckpt = tmp_path / "ckpt_000000000128.zip"
    with zipfile.ZipFile(ckpt, "w") as z:
        z.writestr(CHECKPOINT_META, json.dumps({"steps": 128}))
        buf = io.BytesIO()
        import torch
        torch.save({"policy": _Payload(marker)}, buf)
        z.writestr(PARAMETERS_MEMBER, buf.getvalue())
        z.writestr("variables.pt", buf.getvalue())
    with pytest.raises(ValueError, match="damaged"):
        read_checkpoint(str(ckpt))
    assert not marker.exists()


@pytest.fixture
def no_pickle(monkeypatch):
    """pickle and cloudpickle patched to raise on any load."""
    import cloudpickle

    def refuse(*args, **kwargs):
        raise AssertionError("pickle was called")

    class Refusing(pickle.Unpickler):  # (a class: libraries subclass it at import time)
        def __init__(self, *args, **kwargs):
            refuse()

        def load(self):
            refuse()
    for mod in (pickle, cloudpickle):
        for name in ("load", "loads"):
            monkeypatch.setattr(mod, name, refuse)
    monkeypatch.setattr(pickle, "Unpickler", Refusing)
    monkeypatch.setattr(pickle, "_Unpickler", Refusing)


@pytest.mark.parametrize("path", _pretrained_dirs(), ids=lambda p: os.path.relpath(p, PRETRAINED))
def test_every_committed_agent_loads_without_pickle_and_acts_as_before(path, no_pickle):
    """Each committed agent, final and best, loads with pickle and cloudpickle disabled;
    one converted from the pickled format (``run.json``'s ``converted_from``) gives the
    actions its original model gave on the conversion probe (``conversion.npz``,
    written by ``agents.convert`` from the original) to 1e-6, and one trained in the
    safe format has no probe to keep."""
    from agents.convert import ACTION_TOLERANCE, agent_actor, replay
    from agents.runs import legacy_files
    assert not legacy_files(path)
    with open(os.path.join(path, "run.json")) as f:
        converted = "converted_from" in json.load(f)
    if not converted:
        assert not os.path.exists(os.path.join(path, "conversion.npz"))
        for which in ("final", "best"):
            assert load_policy(path, which=which).which == which
        return
    with np.load(os.path.join(path, "conversion.npz"), allow_pickle=False) as probe:
        for which in ("final", "best"):
            agent = load_policy(path, which=which)
            new = replay(agent_actor(agent), probe[f"{which}_observations"],
                         probe[f"{which}_episode_starts"])
            assert np.max(np.abs(new - probe[f"{which}_actions"])) <= ACTION_TOLERANCE
            assert len(new) == 256 and np.ptp(new) > 0  # (a real episode, actions vary)


def test_convert_refuses_without_trust_and_converts_with_it(tmp_path):
    """A run in the old format (made here with SB3's own save) is refused by the loader
    with the command to convert it; ``agents.convert`` needs ``--trust``, then gives an
    agent with the same actions."""
    from agents.convert import convert, main
    from agents.training import train
    yml = tmp_path / "ppo.yml"
    yml.write_text("default:\n  normalize: true\n  n_envs: 2\n  n_steps: 64\n"
                   "  batch_size: 64\n  n_epochs: 1\n  policy_kwargs: \"dict(net_arch=[8])\"\n")
    out = tmp_path / "run"
    train("QuarterCarMR-v0", "ppo", 128, out=str(out), hyperparams=str(yml),
          eval_freq=64, eval_episodes=2, progress_bar=False, tensorboard=False,
          export_sb3=True)
    # make it an old-format directory: SB3's files at the top, no safe files
    os.replace(out / "sb3" / "model.zip", out / "model.zip")
    os.replace(out / "sb3" / "vecnormalize.pkl", out / "vecnormalize.pkl")
    for f in ("policy.safetensors", "normalize.json"):
        os.remove(out / f)
    shutil.rmtree(out / "best")
    shutil.rmtree(out / "sb3")
    record = json.loads((out / "run.json").read_text())
    for key in ("format", "config", "config_digest", "timesteps_requested"):
        record.pop(key)
    (out / "run.json").write_text(json.dumps(record))
    with pytest.raises(LegacyRunError, match=r"python -m agents.convert .* --trust"):
        load_policy(str(out))
    with pytest.raises(SystemExit, match="--trust"):
        main([str(out)])
    checks = convert(str(out), trust=True)
    assert checks == {"final": 0.0}
    agent = load_policy(str(out))
    assert agent.name == "run" and not os.path.exists(out / "model.zip")


# ----------------------------------------------------------------- bad input
def test_bad_training_input_is_refused_before_any_directory(tmp_path):
    from agents.training import train
    out = tmp_path / "never"
    empty = tmp_path / "empty.yml"
    empty.write_text("")
    five = tmp_path / "five.yml"
    five.write_text("HalfCarMR-v0: 5\n")
    listy = tmp_path / "list.yml"
    listy.write_text("- a\n- b\n")
    cases = [
        ({"hyperparams": str(empty)}, "is empty"),
        ({"hyperparams": str(five)}, "block 'HalfCarMR-v0' must be a mapping"),
        ({"hyperparams": str(listy)}, "expected a mapping"),
        ({"env_id": "HalfCarMX-v0"}, "unknown env id 'HalfCarMX-v0'"),
        ({"n_envs": 0}, "n_envs must be a whole number >= 1, got 0"),
        ({"timesteps": 0}, "timesteps must be an integer >= 1, got 0"),
        ({"timesteps": 12.5}, "timesteps must be an integer, got 12.5"),
        ({"eval_freq": 0}, "eval_freq"),
        ({"checkpoint_freq": -1}, "checkpoint_freq"),
        ({"overrides": {"n_envs": 2.5}}, "n_envs must be a whole number"),
        ({"env_kwargs": {"no_such_keyword": 1}}, "no_such_keyword"),
    ]
    for kw, message in cases:
        args = {"env_id": "HalfCarMR-v0", "algo": "ppo", "out": str(out), **kw}
        with pytest.raises(ValueError, match=message):
            train(**args)
        assert not out.exists(), kw


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_an_unwritable_output_is_refused_before_training(tmp_path):
    from agents.training import train
    locked = tmp_path / "ro"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(RunDirectoryError, match="not writable"):
            train("QuarterCarMR-v0", "ppo", 128, out=str(locked / "run"))
    finally:
        locked.chmod(0o700)


def test_an_output_under_a_file_is_refused_before_training(tmp_path):
    """(Also for root, who may write anywhere: a path under a regular file.)"""
    from agents import benchmark
    from agents.training import train
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(RunDirectoryError, match="is not a directory"):
        train("QuarterCarMR-v0", "ppo", 128, out=str(blocker / "run"))
    with pytest.raises(RunDirectoryError, match="is not a directory"):
        benchmark.main(["--env", "QuarterCarMR-v0", "--policies", "passive", "--out",
                 str(blocker / "res")])


def test_benchmark_counts_and_labels():
    from agents import protocol
    with pytest.raises(ValueError, match="--seeds must be a whole number >= 1, got 0"):
        protocol.benchmark("QuarterCarMR-v0", ["passive"], seeds=0)
    with pytest.raises(ValueError, match="--batch must be a whole number >= 1, got 0"):
        protocol.benchmark("QuarterCarMR-v0", ["passive"], batch=0)
    with pytest.raises(ValueError, match=r"\['passive'\] named more than once"):
        protocol.benchmark("QuarterCarMR-v0", ["passive", "passive"], seeds=1, seconds=1.0)


def test_two_runs_with_the_same_directory_name_get_distinct_labels(tmp_path):
    """Directories of the same base name are labelled by path (no ``name`` in their
    records) and stay two rows; two runs with one ``name`` are refused."""
    from agents import protocol
    a, b = tmp_path / "x" / "agent", tmp_path / "y" / "agent"
    for d in (a, b):
        shutil.copytree(QUICKCAR, d)
        run = json.loads((d / "run.json").read_text())
        run.pop("name")
        (d / "run.json").write_text(json.dumps(run))
    rows = protocol.benchmark("QuarterCarMR-v0", [str(a), str(b)], seeds=1, seconds=1.0)
    assert {r["policy"] for r in rows} == {str(a), str(b)}
    with pytest.raises(ValueError, match="named more than once"):
        protocol.benchmark("QuarterCarMR-v0", [QUICKCAR, str(tmp_path / "x" / "agent"),
                                               os.path.join(PRETRAINED, "QuarterCarMR-v0",
                                                            "ppo-c20-s0")], seeds=1)


def test_a_sweep_budget_below_the_evaluation_interval_is_refused_before_training(tmp_path):
    pytest.importorskip("ray")
    from agents.cluster import sweep
    from agents.runs import RunSpec, final_evaluation
    with pytest.raises(ValueError, match="below the evaluation interval"):
        sweep([RunSpec("QuarterCarMR-v0", "ppo", str(tmp_path / "s"), 0, 128,
                       eval_freq=50_000)])
    assert not (tmp_path / "s").exists()
    assert np.isnan(final_evaluation(str(tmp_path)))  # (a run with no evaluation file)


# ------------------------------------------------------------------ rl-zoo interoperability
def test_zoo_export_loads_back_with_rl_zoo3_and_gives_the_same_actions(tmp_path):
    """``agents.export --zoo`` writes the zoo's layout: rl_zoo3's own loaders (model path,
    saved hyperparameters, the test env with its VecNormalize) give the run's actions;
    ``load_policy`` reads the zoo directory back without unpickling, with the same
    actions; ``rl_zoo3.enjoy`` runs it."""
    import subprocess

    pytest.importorskip("rl_zoo3")
    from rl_zoo3.utils import ALGOS, create_test_env, get_model_path, get_saved_hyperparams

    from agents.export import main
    folder = str(tmp_path / "zoo")
    exp = main([QUICKCAR, "--zoo", folder])
    assert exp.endswith(os.path.join("ppo", "QuarterCarMR-v0_1"))
    assert main([QUICKCAR, "--zoo", folder, "--which", "best"]).endswith("QuarterCarMR-v0_2")
    _, model_path, log_path = get_model_path(1, folder, "ppo", "QuarterCarMR-v0")
    stats = os.path.join(log_path, "QuarterCarMR-v0")
    hyperparams, stats_path = get_saved_hyperparams(stats, test_mode=True)
    env = create_test_env("QuarterCarMR-v0", stats_path=stats_path, hyperparams=hyperparams,
                          should_render=False, seed=3)
    model = ALGOS["ppo"].load(model_path, device="cpu")
    ours, from_zoo = load_policy(QUICKCAR), load_policy(exp)
    assert from_zoo.env_id == "QuarterCarMR-v0" and from_zoo.normalizer is not None
    obs = env.reset()
    for _ in range(50):
        raw = env.get_original_obs()
        action, _ = model.predict(obs, deterministic=True)
        np.testing.assert_allclose(ours.predict(raw)[0], action, atol=1e-6)
        np.testing.assert_allclose(from_zoo.predict(raw)[0], action, atol=1e-6)
        obs, *_ = env.step(action)
    env.close()
    r = subprocess.run([sys.executable, "-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env",
                        "QuarterCarMR-v0", "-f", folder, "--exp-id", "1", "--gym-packages",
                        "suspension_env", "--no-render", "-n", "1100"],
                       capture_output=True, text=True, timeout=300, cwd=str(tmp_path))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Episode Length 1000" in r.stdout
    # an args.yml that names the env with the zoo's EnvironmentName (a str subclass
    # PyYAML writes as a tagged object) reads as its plain id
    import collections

    import yaml
    from rl_zoo3.utils import EnvironmentName

    from agents import zoo
    args = os.path.join(exp, "QuarterCarMR-v0", zoo.ARGS_FILE)
    with open(args, "w") as f:
        yaml.dump(collections.OrderedDict([("algo", "ppo"),
                                           ("env", EnvironmentName("QuarterCarMR-v0")),
                                           ("env_kwargs", None)]), f)
    assert zoo.read_yaml(args)["env"] == "QuarterCarMR-v0"
    assert load_policy(exp).env_id == "QuarterCarMR-v0"


def test_a_zoo_experiment_is_read_without_running_its_pickles(tmp_path):
    """The vecnormalize.pkl reader builds numpy arrays and records state, nothing else: a
    pickle naming another callable is refused, and nothing it names runs."""
    from agents import zoo
    from agents.export import export_zoo
    exp = export_zoo(QUICKCAR, str(tmp_path / "zoo"))
    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))
    bad = os.path.join(exp, "QuarterCarMR-v0", zoo.VECNORMALIZE_FILE)
    with open(bad, "wb") as f:
        pickle.dump(Payload(), f)
    with pytest.raises(pickle.UnpicklingError, match="is not among the classes"):
        load_policy(exp)
    assert not marker.exists()
    # a YAML file with another Python tag is refused by the zoo loader
    config = os.path.join(exp, "QuarterCarMR-v0", zoo.CONFIG_FILE)
    with open(config, "w") as f:
        f.write("normalize: !!python/object/apply:os.system ['true']\n")
    import yaml
    with pytest.raises(yaml.constructor.ConstructorError, match="refused"):
        zoo.read_yaml(config)


def test_unsupported_zoo_keys_fail_with_the_supported_ones(tmp_path):
    from agents.training import train
    for key, value in (("env_wrapper", "gymnasium.wrappers.TimeAwareObservation"),
                       ("frame_stack", 4), ("callback", "x.Y"), ("learning_rat", 1e-3)):
        with pytest.raises(ValueError, match=rf"\['{key}'\] are not supported for ppo.*"
                                             r"supported: the zoo keys"):
            train("QuarterCarMR-v0", "ppo", 64, out=str(tmp_path / key),
                  overrides={key: value})
        assert not (tmp_path / key).exists()


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
