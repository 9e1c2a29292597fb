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
QUICKCAR = os.path.join(PRETRAINED, "QuarterCarMR-v0", "ppo-s0")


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
    """Each committed agent, final and best, loads with pickle and cloudpickle disabled
    and gives the actions its original (pickled) model gave on the conversion probe
    (``conversion.npz``, written by ``agents.convert`` from the original) to 1e-6."""
    from agents.convert import ACTION_TOLERANCE, agent_actor, replay
    from agents.runs import legacy_files
    assert not legacy_files(path)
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
                                                            "ppo-s0")], seeds=1)


def test_a_sweep_budget_below_the_evaluation_interval_is_refused_before_training(tmp_path):
    pytest.importorskip("ray")
    from agents.cluster import sweep
    from agents.runs import RunSpec, final_evaluation
    with pytest.raises(ValueError, match="below the evaluation interval"):
        sweep([RunSpec("QuarterCarMR-v0", "ppo", str(tmp_path / "s"), 0, 128,
                       eval_freq=50_000)])
    assert not (tmp_path / "s").exists()
    assert np.isnan(final_evaluation(str(tmp_path)))  # (a run with no evaluation file)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
