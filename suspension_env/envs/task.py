"""The task: what the policy sees and what it is paid, apart from the car's physics.

A :class:`Task` is built from the car's signal names (outputs, states, body degrees of
freedom, corners), the configuration's ``observation``, ``preview``, ``sensor_noise``
and ``reward_weights``, and the car's scales (working space, bump stop, actuator
scales).  It holds, each defined once as a named list: the observation (its signals,
their sources and scales; :mod:`~suspension_env.envs.observations`), the reward terms
and the episode metrics the car has (:data:`~suspension_env.envs.rewards.TERMS`,
:data:`~suspension_env.envs.rewards.METRICS`), and the termination rules (bump stop,
observation bound; :data:`~suspension_env.envs.layout.TERMINATIONS`).  The physics
(:class:`~suspension_env.envs.car.CarSimulation`: parameter draws, discretisation, the
step, the road) asks it for the kernel's constants and for the pieces of ``info``; the
compiled step computes the task's per-step values (``_kernels._task_step``), with the
offsets the layout generates from these lists.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .layout import OBS_EPISODE, OBS_OUTPUT, OBS_STATE, TERMINATIONS, KernelLayout, constants
from .observations import EPISODE_SIGNALS, PRESETS, preset_signals, scale_of
from .rewards import METRICS, TERMS, RewardWeights, episode_metrics, present

#: observation bound in scaled units: signals are divided by physical scales of their
#: normal range, so only a blow-up or an implausible plant gets near it; an episode whose
#: observation leaves it ends (``"observation_out_of_range"``)
OBS_BOUND = 1000.0


class Task:
    """The observation, reward, termination and episode summary of one car
    configuration (module docstring).  Public: ``observation_names``,
    ``observation_scale``, ``observation_signals`` (without the preview),
    ``episode_signals`` (those observed), ``terms``, ``metrics``,
    ``reward_term_names``, ``reward_weights``, ``working_space``, ``bump_stop``,
    ``force_scale``, ``preview``, ``sensor_noise``."""

    def __init__(self, observation: str | Sequence[str], outputs: Sequence[str],
                 states: Sequence[str], body_dofs: Sequence[str], n_actuators: int, preview: int,
                 sensor_noise: float, reward_weights: RewardWeights, working_space: float,
                 bump_stop: float, actuator_scales: Mapping[str, float]):
        self.body_dofs, self.n_actuators = tuple(body_dofs), n_actuators
        self.preview, self.sensor_noise = preview, sensor_noise
        self.working_space, self.bump_stop = working_space, bump_stop
        #: the actuator force that the effort term and the force observations scale by [N]
        self.force_scale = float(actuator_scales["force"])
        self.reward_weights = reward_weights
        signals, sources = _resolve(observation, outputs, states, body_dofs, n_actuators)
        #: the observation's signals (less the preview) and their ``(kind, name or j)``
        self.observation_signals = tuple(signals)
        self._sources = sources
        #: the episode signals observed (their values sit in the car's data, in order)
        self.episode_signals = tuple(dict.fromkeys(
            s for s, (kind, _) in zip(signals, sources) if kind == OBS_EPISODE))
        self.observation_names = (*signals, *self._preview_names("roll" in body_dofs))
        self.observation_scale = np.array([scale_of(s, working_space, actuator_scales)
                                           for s in self.observation_names])
        #: the reward terms and episode metrics this car has
        self.terms = present(TERMS, body_dofs)
        self.metrics = present(METRICS, body_dofs)
        #: the names of the reward terms, in ``info["reward_terms"]`` order
        self.reward_term_names = tuple(t.name for t in self.terms)

    # ------------------------------------------------------------------ the kernel
    def sources(self, signal_index: Mapping[str, int]) -> list[tuple[int, int]]:
        """The observation's sources as the layout takes them, ``(kind, index)``: an
        output's index in ``y`` (``signal_index``), a state's in ``x``, an episode
        signal's among :attr:`episode_signals`."""
        return [(kind, signal_index[s] if kind == OBS_OUTPUT else
                 self.episode_signals.index(s) if kind == OBS_EPISODE else j)
                for s, (kind, j) in zip(self.observation_signals, self._sources)]

    def constants(self, layout: KernelLayout) -> np.ndarray:
        """The kernel's float constants ``K`` (:func:`~suspension_env.envs.layout.constants`)."""
        return constants(layout, self.terms, self.reward_weights.as_dict(),
                         self.working_space, self.force_scale, self.bump_stop, OBS_BOUND,
                         self.observation_scale[:len(self.observation_signals)])

    def set_reward_weights(self, weights: RewardWeights | Mapping[str, float]) -> None:
        """Pay with ``weights`` (a ``RewardWeights`` or a dict of its fields) from now on;
        the car rebuilds :meth:`constants`."""
        self.reward_weights = RewardWeights.from_any(weights)

    def episode_signal_values(self, car: object) -> list[float]:
        """The observed episode signals' values for the episode ``car`` (a
        :class:`~suspension_env.envs.car.CarSimulation`) starts."""
        return [EPISODE_SIGNALS[e].value(car) for e in self.episode_signals]

    # ------------------------------------------------------------------ info
    @staticmethod
    def termination(code: int) -> str | None:
        """Why the episode ended, from the kernel's termination code (None: it did not)."""
        return TERMINATIONS[code - 1] if code else None

    def episode_metrics(self, acc: np.ndarray, layout: KernelLayout,
                        control_dt: float) -> dict:
        """The episode summary so far, from the kernel's running sums."""
        return episode_metrics(acc, layout, self.metrics, control_dt)

    def observation_from(self, layout: KernelLayout, index: np.ndarray) -> _Observer:
        """What assembles the observation outside the kernel (with preview or noise)."""
        return _Observer(self, layout, index)

    def _preview_names(self, full_tracks: bool) -> list[str]:
        if not self.preview:
            return []
        ks = range(1, self.preview + 1)
        if full_tracks:
            return [f"preview_l{k}" for k in ks] + [f"preview_r{k}" for k in ks]
        return [f"preview_{k}" for k in ks]


class _Observer:
    """The observation from a car's arrays in Python (the kernel writes it itself when
    there is neither preview nor noise): the same sources and scales."""

    def __init__(self, task: Task, layout: KernelLayout, index: np.ndarray):
        self.task, self.layout = task, layout
        kinds = index[layout.l_obs_kind:layout.l_obs_kind + layout.n_obs]
        js = index[layout.l_obs_index:layout.l_obs_index + layout.n_obs]
        #: per source kind: which observation entries, and their indices in the source
        self.by_kind = {kind: (kinds == kind, js[kinds == kind])
                        for kind in (OBS_OUTPUT, OBS_STATE, OBS_EPISODE)}

    def __call__(self, y: np.ndarray, x: np.ndarray, packed: np.ndarray,
                 preview: np.ndarray | None, noise_rng) -> np.ndarray:
        """Scaled float32 observation from the outputs ``y``, the state ``x``, the car's
        data ``packed`` (episode signals), the previewed road heights and the noise
        stream."""
        lay, task = self.layout, self.task
        vals = np.empty(lay.n_obs)
        for kind, source in ((OBS_OUTPUT, y), (OBS_STATE, x),
                             (OBS_EPISODE, packed[lay.p_episode:lay.p_size])):
            mask, j = self.by_kind[kind]
            vals[mask] = source[j]
        if preview is not None:
            vals = np.concatenate([vals, preview])
        obs = vals / task.observation_scale
        if task.sensor_noise:
            obs = obs + task.sensor_noise * noise_rng.standard_normal(obs.size)
        return obs.astype(np.float32)


def _resolve(observation, outputs, states, body_dofs, n):
    """Observation signal names and their sources ``(kind, j)``: an output (or
    ``z_acc_wk``), state ``j`` of the linear model, or an episode signal
    (:data:`~suspension_env.envs.observations.EPISODE_SIGNALS`)."""
    if isinstance(observation, str):
        names = preset_signals(observation, tuple(outputs), tuple(states),
                               tuple(body_dofs), n)
        if observation == "full_state":  # the states themselves, not outputs
            return names, [(OBS_STATE, j) for j in range(len(names))]
        return names, [(OBS_OUTPUT, 0)] * len(names)
    names = []  # (a preset's name in the list stands for its signals, e.g. sensors+speed)
    for s in observation:
        names += (preset_signals(s, tuple(outputs), tuple(states), tuple(body_dofs), n)
                  if s in PRESETS else [s])
    twice = sorted({s for s in names if names.count(s) > 1})
    if twice:
        raise ValueError(f"observation signal(s) {twice} named more than once in "
                         f"{list(observation)}")
    index = {s: j for j, s in enumerate(states)}
    outs = set(outputs)
    bad = [s for s in names if s not in outs and s not in index and s not in EPISODE_SIGNALS]
    if bad:
        raise ValueError(f"unknown observation signal(s) {bad}; available: outputs "
                         f"{sorted(outs)}, states {list(states)} and episode signals "
                         f"{list(EPISODE_SIGNALS)}")
    return names, [(OBS_OUTPUT, 0) if s in outs else (OBS_EPISODE, 0)
                   if s in EPISODE_SIGNALS else (OBS_STATE, index[s]) for s in names]
