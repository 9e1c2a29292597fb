"""The env's configuration: one frozen dataclass behind every entry point."""

from __future__ import annotations

import dataclasses
import inspect
import typing

import gymnasium as gym
import numpy as np
import pytest

import suspension_env  # noqa: F401 (registers the ids)
from suspension_env.envs.config import EnvConfig, EnvOptions
from suspension_env.envs.core import SuspensionEnv
from suspension_env.envs.rewards import RewardWeights
from suspension_env.envs.vector import SuspensionVectorEnv


def test_options_are_the_config_fields_with_their_types():
    names = [f.name for f in dataclasses.fields(EnvConfig)]
    assert list(EnvOptions.__annotations__) == names
    assert typing.get_type_hints(EnvOptions) == typing.get_type_hints(EnvConfig)


def test_every_entry_point_shares_the_config():
    cfg = EnvConfig(road="iso:D", speed=15.0, episode_seconds=0.5, preview=3,
                    reward_weights={"effort": 0.1})
    single = SuspensionEnv("HalfCarMR-v0", cfg)
    made = gym.make("HalfCarMR-v0", road="iso:D", speed=15.0, episode_seconds=0.5, preview=3,
                    reward_weights={"effort": 0.1}).unwrapped
    vec = SuspensionVectorEnv("HalfCarMR-v0", 2, cfg)
    assert single.config == made.config == vec.config == cfg
    assert cfg.reward_weights == RewardWeights(effort=0.1)
    # keywords replace fields of a given config
    assert SuspensionEnv("HalfCarMR-v0", cfg, speed=10.0).config == dataclasses.replace(
        cfg, speed=10.0)
    # the same episodes from either
    o1, _ = single.reset(seed=3)
    o2, _ = made.reset(seed=3)
    o3, _ = vec.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(o1, o3[0])


def test_help_and_signatures_show_the_keywords_and_properties():
    params = inspect.signature(SuspensionEnv.__init__).parameters
    assert params["config"].annotation in ("EnvConfig | None", EnvConfig | None)
    assert "Unpack[EnvOptions]" in str(params["options"].annotation)
    doc = EnvConfig.__doc__
    for f in dataclasses.fields(EnvConfig):
        assert f"``{f.name}``" in doc, f.name  # every field documented
    # the car's public attributes are real properties of the env class, with docs
    for name in ("n_actuators", "command_limit", "observation_names", "working_space",
                 "state", "params", "reward_weights", "config"):
        prop = inspect.getattr_static(SuspensionEnv, name)
        assert isinstance(prop, property) and prop.__doc__, name
        assert "return" in typing.get_type_hints(prop.fget), name


@pytest.mark.parametrize("kw, match", [
    ({"control_dt": -0.01}, r"EnvConfig\.control_dt must be > 0"),
    ({"control_dt": 0.0105}, "integer multiple"),
    ({"randomize": "yes"}, r"EnvConfig\.randomize must be True or False"),
    ({"record_road": 1}, r"EnvConfig\.record_road must be True or False"),
    ({"preview": 2.5}, r"EnvConfig\.preview must be an integer"),
    ({"preview": -1}, r"EnvConfig\.preview must be an integer >= 0"),
    ({"max_episode_steps": 0}, r"EnvConfig\.max_episode_steps must be an integer >= 1"),
    ({"episode_seconds": 0.015}, "whole number of control steps"),
    ({"episode_seconds": 0.3, "max_episode_steps": 40}, "disagree"),
    ({"run_in_seconds": -1.0}, r"EnvConfig\.run_in_seconds must be >= 0"),
    ({"sensor_noise": float("nan")}, r"EnvConfig\.sensor_noise must be a finite"),
    ({"speed": 0.05}, "standing still"),
    ({"speed": "fast"}, r"EnvConfig\.speed must be a real number"),
    ({"observation": []}, "preset name or a list of signal names"),
    ({"load": "braking"}, "load must be None, a LoadScenario, a LoadDraw, .random. or a mapping"),
    ({"reward_weights": {"smoothness": 1.0}}, "unknown parameter name"),
])
def test_bad_values_are_refused_at_the_config(kw, match):
    with pytest.raises(ValueError, match=match):
        EnvConfig(**kw)
    with pytest.raises(ValueError, match=match):  # and through every entry point
        SuspensionEnv("HalfCarMR-v0", **kw)
    with pytest.raises(ValueError, match=match):
        SuspensionVectorEnv("HalfCarMR-v0", 2, **kw)


def test_unknown_keywords_are_a_type_error_naming_the_valid_ones():
    with pytest.raises(TypeError, match=r"unknown env keyword\(s\) \['wheel_count'\].*road"):
        SuspensionEnv("HalfCarMR-v0", wheel_count=3)
    with pytest.raises(TypeError, match="unknown env keyword"):
        SuspensionVectorEnv("HalfCarMR-v0", 2, wheel_count=3)
    with pytest.raises(TypeError, match="config must be an EnvConfig"):
        SuspensionEnv("HalfCarMR-v0", {"road": "iso:D"})


def test_the_config_is_frozen():
    cfg = EnvConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.speed = 3.0


# ---------------------------------------------------------------- the kernel's layout
def test_a_kernel_refuses_a_layout_made_for_other_fields():
    """The layout reaches the kernels as an int array of its fields with a fingerprint of
    their names last (``layout.LAYOUT_CHECK``); a kernel whose cached code was compiled
    for another field list sees a different fingerprint and raises, instead of reading
    offsets by the wrong names."""
    from suspension_env.envs._kernels import car_run_in
    from suspension_env.envs.layout import LAYOUT_CHECK
    car = SuspensionEnv("HalfCarMR-v0").sim
    assert car.kernel_layout[-1] == LAYOUT_CHECK
    assert tuple(car.kernel_layout[:-1]) == tuple(car.layout)
    stale = car.kernel_layout.copy()
    stale[-1] += 1
    rows = np.zeros((2, car.layout.nr))
    rt = np.zeros((car.layout.nx + car.layout.nr, car.layout.nx))
    car_run_in(car.x.copy(), rows, 0, 1, 1, rt, car.kernel_layout)  # (the right one runs)
    with pytest.raises(RuntimeError, match="stale numba cache"):
        car_run_in(car.x.copy(), rows, 0, 1, 1, rt, stale)


@pytest.mark.parametrize("env_id", ["QuarterCarMR-v0", "HalfCarMR-v0", "FullCarSharp-v0"])
def test_the_kernel_layout_names_every_offset_once(env_id):
    """The arrays' blocks tile them without gaps or overlaps, and the layout's term and
    metric slots follow the task's tables (absent ones -1)."""
    from suspension_env.envs.rewards import METRICS, TERMS
    car = SuspensionEnv(env_id, observation=["z_acc", "speed", "road_class"]).sim
    lay = car.layout
    p = [0, lay.p_ct, lay.p_dt, lay.p_u_lim, lay.p_kt, lay.p_ct_tire, lay.p_static,
         lay.p_episode, lay.p_size]
    assert p == sorted(p) and lay.p_u_lim + 1 == lay.p_kt and lay.p_size == car.packed.size
    assert lay.p_size - lay.p_episode == 2  # the two episode signals observed
    assert [lay.o_reward, lay.o_max_defl, lay.o_code, lay.o_refused, lay.o_removed,
            lay.o_terms] == list(range(6))
    assert lay.o_obs - lay.o_terms == len(car.reward_term_names)
    assert lay.o_size - lay.o_obs == lay.n_obs == 3
    have = [t.name for t in TERMS if getattr(lay, f"t_{t.name}") >= 0]
    assert tuple(have) == car.reward_term_names
    assert [getattr(lay, f"t_{t}") for t in have] == list(range(len(have)))
    slots = sorted((getattr(lay, f"a_{m.name}"), m) for m in METRICS
                   if getattr(lay, f"a_{m.name}") >= 0)
    at = 1
    for start, m in slots:  # contiguous after the step count
        assert start == at
        at += lay.n if m.per_corner else 1
    assert at == lay.a_size == car.acc.size
    assert lay.k_size == car.constants.size
    assert np.array_equal(car.constants[lay.k_weights:lay.k_obs_scale],
                          [getattr(car.reward_weights, t) for t in have])


def test_speed_and_road_class_are_observable():
    env = SuspensionEnv("HalfCarMR-v0", observation=["z_acc", "speed", "road_class"],
                        speed=15.0, road="iso:D")
    obs, _ = env.reset(seed=0)
    assert env.observation_names == ("z_acc", "speed", "road_class")
    scale = env.observation_scale
    assert obs[1] * scale[1] == pytest.approx(15.0) and obs[2] * scale[2] == pytest.approx(3)
    for _ in range(3):
        obs = env.step(np.zeros(2))[0]
        assert obs[1] * scale[1] == pytest.approx(15.0)
        assert obs[2] * scale[2] == pytest.approx(3)  # ISO class D: A = 0
    # with preview or noise the observation is assembled outside the kernel: the same
    noisy = SuspensionEnv("HalfCarMR-v0", observation=["speed", "road_class"], speed=15.0,
                          road="bump", preview=2)
    obs, _ = noisy.reset(seed=0)
    assert obs[0] * noisy.observation_scale[0] == pytest.approx(15.0)
    assert obs[1] == pytest.approx(-1 / noisy.observation_scale[1])  # not an ISO road
    with pytest.raises(ValueError, match="episode signals"):
        SuspensionEnv("HalfCarMR-v0", observation=["altitude"])


def test_a_preset_in_an_observation_list_stands_for_its_signals():
    """``["sensors", "speed"]`` is the sensors preset, then the episode's speed (drawn per
    episode, the same over it); a signal named twice is refused, naming it."""
    sensors = SuspensionEnv("HalfCarMR-v0").observation_names
    env = SuspensionEnv("HalfCarMR-v0", observation=["sensors", "speed"], speed=(5.0, 35.0))
    assert env.observation_names == (*sensors, "speed")
    speeds = set()
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        speeds.add(round(float(obs[-1] * env.observation_scale[-1]), 6))
        assert obs[-1] * env.observation_scale[-1] == pytest.approx(env.sim.speed)
    assert len(speeds) == 3 and all(5.0 <= v <= 35.0 for v in speeds)
    with pytest.raises(ValueError, match=r"\['z_acc'\] named more than once"):
        SuspensionEnv("HalfCarMR-v0", observation=["sensors", "z_acc"])


def test_reward_scaling_divides_each_episode_by_its_road_excitation():
    """``reward_scaling="road"`` divides every step's reward by ``Gd(n0) V`` relative to
    class C at 20 m/s (exactly, against the same episode unscaled); that is the quarter
    car's comfort variance's own scaling, from the road spectrum, within 10 % from class A
    at 5 m/s to class D at 35 m/s."""
    from suspension_env.envs.rewards import road_excitation
    assert road_excitation("D", 30.0) == pytest.approx(6.0)
    assert road_excitation("A", 5.0) == pytest.approx(1 / 64)
    assert road_excitation(None, 20.0) == road_excitation("C", 0.0) == 1.0
    plain = SuspensionEnv("HalfCarMR-v0", road="iso:D", speed=30.0)
    scaled = SuspensionEnv("HalfCarMR-v0", road="iso:D", speed=30.0, reward_scaling="road")
    plain.reset(seed=4)
    scaled.reset(seed=4)
    for _ in range(5):
        r = plain.step(np.array([0.3, -0.2]))[1]
        assert scaled.step(np.array([0.3, -0.2]))[1] == pytest.approx(r / 6.0, rel=1e-12)
    ratios = []
    for cls, speed in (("A", 5.0), ("C", 20.0), ("D", 35.0)):
        env = SuspensionEnv("QuarterCarMR-v0", road=f"iso:{cls}", speed=speed)
        env.reset(seed=0)
        (rms,) = env.road_response_rms(["z_acc"], weighting="Wk").values()
        ratios.append(rms**2 / road_excitation(cls, speed))
    assert max(ratios) / min(ratios) < 1.1
    smooth = SuspensionEnv("HalfCarMR-v0", road="iso:A", speed=5.0, reward_scaling="road")
    smooth.reset(seed=0)  # (1/64 of class C at 20 m/s, divided by the floor 1/2 instead)
    assert smooth.unwrapped.sim.reward_gain == pytest.approx(2.0)
    floorless = SuspensionEnv("HalfCarMR-v0", road="iso:A", speed=5.0, reward_scaling="road",
                              reward_scaling_floor=1e-3)
    floorless.reset(seed=0)
    assert floorless.unwrapped.sim.reward_gain == pytest.approx(64.0)
    with pytest.raises(ValueError, match="reward_scaling must be one of"):
        SuspensionEnv("HalfCarMR-v0", reward_scaling="speed")
    with pytest.raises(ValueError, match="reward_scaling_floor"):
        SuspensionEnv("HalfCarMR-v0", reward_scaling_floor=0.0)


def test_a_terminated_episode_is_charged_for_the_steps_it_had_left():
    """``termination_penalty`` charges, on the terminating step, that many reward units
    per control step the episode had left; the vector env charges the same."""
    from suspension_env.envs.vector import SuspensionVectorEnv
    kw = {"road": "iso:F", "speed": 35.0, "run_in_seconds": 0.0, "episode_seconds": 3.0}

    def last_step(**extra):
        env = SuspensionEnv("FullCarMR-v0", **kw, **extra)
        env.reset(seed=0)
        for t in range(1, 301):
            _, r, term, trunc, info = env.step(np.zeros(4))
            if term or trunc:
                return t, r, info.get("termination")
        raise AssertionError("the episode did not end")

    t, r, why = last_step()
    assert why == "bump_stop" and t < 300
    t2, r2, _ = last_step(termination_penalty=2.0)
    assert t2 == t and r2 == pytest.approx(r - 2.0 * (300 - t), rel=1e-12)
    venv = SuspensionVectorEnv("FullCarMR-v0", 2, **kw, termination_penalty=2.0)
    venv.reset(seed=[0, 0])
    for _ in range(t):
        _, rv, term, _, _ = venv.step(np.zeros((2, 4)))
    assert term.all() and rv == pytest.approx([r2, r2], rel=1e-12)
    with pytest.raises(ValueError, match="termination_penalty"):
        SuspensionEnv("FullCarMR-v0", termination_penalty=-1.0)


# ---------------------------------------------------------------- roads and speeds per episode
def test_roads_and_speeds_are_drawn_per_episode_from_the_seed():
    env = SuspensionEnv("HalfCarMR-v0", road="iso:B-D", speed=(10.0, 30.0),
                        observation=["z_acc", "speed", "road_class"], episode_seconds=0.05)
    assert [r.label for r in env.sim.road_set] == ["iso:B", "iso:C", "iso:D"]
    seen = []
    env.reset(seed=7)
    for _ in range(40):
        _, info = env.reset()
        seen.append((info["road"], info["speed"]))
        assert 10.0 <= info["speed"] <= 30.0 and env.speed == info["speed"]
        obs = env.step(np.zeros(2))[0]
        scale = env.observation_scale
        assert obs[1] * scale[1] == pytest.approx(info["speed"], rel=1e-6)
        assert obs[2] * scale[2] == pytest.approx("ABCDEFGH".index(info["road"][-1]))
    roads = {r for r, _ in seen}
    assert roads == {"iso:B", "iso:C", "iso:D"}
    assert len({v for _, v in seen}) == 40  # a new speed every episode
    # reproducible from the seed, and the episode summary says what it was
    again = SuspensionEnv("HalfCarMR-v0", road="iso:B-D", speed=(10.0, 30.0),
                          observation=["z_acc", "speed", "road_class"], episode_seconds=0.05)
    again.reset(seed=7)
    assert [(i["road"], i["speed"]) for i in (again.reset()[1] for _ in range(40))] == seen
    while True:
        *_, term, trunc, info = env.step(np.zeros(2))
        if term or trunc:
            break
    assert (info["episode_metrics"]["road"], info["episode_metrics"]["speed"]) == (
        env.sim.road_label, env.speed)


def test_the_draws_leave_the_other_streams_as_they_were():
    """With one road and one speed the parameters, road and noise streams are those of a
    car with a set and a range: pinning both gives the same episode."""
    one = SuspensionEnv("HalfCarMR-v0", road="iso:C", speed=20.0)
    many = SuspensionEnv("HalfCarMR-v0", road=["iso:B", "iso:C"], speed=(15.0, 25.0))
    o1, i1 = one.reset(seed=3)
    o2, i2 = many.reset(seed=3, options={"road": "iso:C", "speed": 20.0})
    assert i1["params"] == i2["params"]
    np.testing.assert_array_equal(o1, o2)
    for _ in range(20):
        np.testing.assert_array_equal(one.step(np.ones(2))[0], many.step(np.ones(2))[0])


def test_pinning_one_leaves_the_others_draw():
    env = SuspensionEnv("HalfCarMR-v0", road="iso:A-H", speed=(5.0, 35.0))
    free = [env.reset(seed=s)[1] for s in range(6)]
    pinned = [env.reset(seed=s, options={"speed": 12.5})[1] for s in range(6)]
    assert [i["road"] for i in pinned] == [i["road"] for i in free]
    assert {i["speed"] for i in pinned} == {12.5}
    roads = [env.reset(seed=s, options={"road": "iso:E"})[1] for s in range(6)]
    assert [i["speed"] for i in roads] == [i["speed"] for i in free]


def test_each_car_of_the_vector_env_draws_its_own():
    vec = SuspensionVectorEnv("QuarterCarMR-v0", 6, road="iso:A-H", speed=(5.0, 35.0))
    _, infos = vec.reset(seed=0)
    for i in range(6):
        single = SuspensionEnv("QuarterCarMR-v0", road="iso:A-H", speed=(5.0, 35.0))
        _, info = single.reset(seed=i)
        assert (infos["road"][i], infos["speed"][i]) == (info["road"], info["speed"])
    assert len(set(infos["speed"])) == 6


@pytest.mark.parametrize("kw, match", [
    ({"road": "iso:D-B"}, "first not after the last"),
    ({"road": "iso:B-Z"}, "range of ISO 8608 classes"),
    ({"road": ["iso:B", "gravel"]}, "unknown road 'gravel'"),
    ({"speed": (30.0, 10.0)}, "low <= high"),
    ({"speed": (0.0, 10.0)}, "low <= high"),
    ({"speed": (1.0, 2.0, 3.0)}, "a range"),
    ({"speed": 0.0, "road": ["iso:C", "bump"]}, "needs speed > 0"),
])
def test_bad_sets_and_ranges_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        SuspensionEnv("HalfCarMR-v0", **kw)


def test_bad_pins_are_refused_before_anything_changes():
    env = SuspensionEnv("HalfCarMR-v0", road="iso:B-D", speed=(10.0, 30.0))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="pins one episode's speed"):
        env.reset(options={"speed": (10.0, 12.0)})
    with pytest.raises(ValueError, match="standing still"):
        env.reset(options={"speed": 0.05})
    with pytest.raises(ValueError, match="needs speed > 0"):
        env.reset(options={"speed": 0.0, "road": "bump"})


# ---------------------------------------------------------------- physics and task apart
def test_the_task_is_an_object_of_its_own():
    """The task is built from signal lists alone (no car), and the car's observation,
    reward terms and constants are the task's."""
    from suspension_env.envs.layout import build_layout
    from suspension_env.envs.task import OBS_BOUND, Task
    outputs = ("z", "z_acc", "defl1", "defl1_vel", "tire1", "zu1_vel", "Fa1", "z_acc_wk")
    task = Task(["z_acc", "defl1", "speed"], outputs, ("z", "zu1"), ("z",), 1,
                preview=2, sensor_noise=0.0, reward_weights=RewardWeights(power=2.0),
                working_space=0.08, bump_stop=0.12,
                actuator_scales={"force": 1000.0, "current": 1.0, "extension": 1.0,
                                 "extension_rate": 1.0})
    assert task.observation_names == ("z_acc", "defl1", "speed", "preview_1", "preview_2")
    assert list(task.observation_scale) == [5.0, 0.08, 20.0, 0.05, 0.05]
    assert task.reward_term_names == ("comfort", "travel", "tire", "effort", "deflection",
                                      "power")  # no pitch, no roll: a body of heave only
    assert task.episode_signals == ("speed",)
    idx = {s: i for i, s in enumerate(outputs)}
    assert task.sources(idx) == [(0, 1), (0, 2), (2, 0)]
    lay, _ = build_layout(3, 1, 1, len(outputs), False, idx, [], task.sources(idx),
                              task.terms, task.metrics, 1)
    K = task.constants(lay)
    assert K[lay.k_weights + lay.t_power] == 2.0 and K[lay.k_obs_bound] == OBS_BOUND
    assert Task.termination(2) == "bump_stop" and Task.termination(0) is None
    # the car's
    env = SuspensionEnv("QuarterCarMR-v0", observation=["z_acc", "defl1", "speed"],
                        preview=2)
    sim = env.sim
    assert isinstance(sim.task, Task)
    assert sim.observation_names == sim.task.observation_names == task.observation_names
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs, sim.observe())
