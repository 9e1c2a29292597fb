"""One policy protocol for every baseline, and the runtime of linear controllers.

Every baseline is a :class:`Policy`: Stable-Baselines3's ``predict(observation, state,
episode_start, deterministic) -> (action, state)`` and ``reset()``, so that
``stable_baselines3.common.evaluation.evaluate_policy`` scores baselines and agents
alike.  A policy reads only its observation, by the env's ``observation_names``, and
commands through the env's own mapping (``command_to_action``): a command beyond the
actuator's limit becomes ``|a| > 1``, which the env clips and counts; through an MR
damper the env enforces the semi-active constraint on the force the baseline asks for.

Linear controllers are designed in continuous time on the nominal plant
(``env.unwrapped.linear_model()``) and run discretised at the env's ``control_dt`` by
the bilinear (Tustin) transform, the usual choice for a controller whose input is
sampled (it maps the stable left half plane onto the unit disc and keeps the frequency
response close below the Nyquist frequency); ``linear_controller()`` returns the
continuous ``control.StateSpace`` with the env's signal names as inputs and ``u1..un``
as outputs, so ``control.interconnect`` closes the loop by name.

Every policy pickles (and ``copy.deepcopy`` copies it) with its internal controller
state, so that it can go to a subprocess or a Ray task by value: python-control's
``StateSpace`` cannot be pickled (it keeps lambdas as its update and output functions),
so :meth:`Policy.__getstate__` stores each one the policy holds (in an attribute, or in
a list, tuple, dict or dataclass there) as its matrices, sampling time and signal names,
and :meth:`Policy.__setstate__` builds it again.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    import control as ct
    import gymnasium as gym

DISCRETISATION = "bilinear"  #: how linear controllers are discretised (``StateSpace.sample``)


class Policy:
    """A baseline controller on one env configuration.

    ``signals``: the names (from the env's ``observation_names``) the policy reads; a
    missing one raises ``ValueError`` naming it and the ``observation=`` to pass.
    Subclasses implement :meth:`command` (physical signals -> physical commands, rows).
    """

    name = "policy"
    description = ""
    privileged = False  #: reads signals a production car does not measure

    def __init__(self, env: gym.Env, signals: Iterable[str]):
        uw = env.unwrapped
        self.env_id = uw.env_id
        self.n_actuators = uw.n_actuators
        self.signals = tuple(signals)
        names = list(uw.observation_names)
        missing = [s for s in self.signals if s not in names]
        if missing:
            raise ValueError(f"baseline {self.name!r} reads {missing}, which the env's "
                             f"observation lacks; make the env with observation="
                             f"{list(self.signals)!r} (or a list containing them)")
        self._n_obs = len(names)
        self._idx = np.array([names.index(s) for s in self.signals], dtype=int)
        self._scale = np.asarray(uw.observation_scale, dtype=float)[self._idx]
        self._command_to_action = uw.command_to_action

    # ---------------------------------------------------------------- SB3 protocol
    def predict(self, observation: np.ndarray, state: object | None = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True,
                ) -> tuple[np.ndarray, object | None]:
        """Action(s) for one observation ``(m,)`` or a batch ``(N, m)``; ``state`` and
        ``episode_start`` as in Stable-Baselines3 (a static policy returns ``None``)."""
        obs = np.asarray(observation, dtype=float)
        single = obs.ndim == 1
        rows = obs[None] if single else obs
        if rows.ndim != 2 or rows.shape[1] != self._n_obs:
            raise ValueError(f"observation must have shape ({self._n_obs},) or (N, "
                             f"{self._n_obs}) for {self.env_id}, got {obs.shape}")
        sig = rows[:, self._idx] * self._scale  # physical units
        state = self._start_rows(state, episode_start, rows.shape[0])
        u, state = self.command(sig, state)
        a = self._command_to_action(u).astype(np.float32)
        return (a[0] if single else a), state

    def reset(self) -> None:
        """Forget any internal state (a new episode for every row)."""

    def command(self, signals: np.ndarray, state: object | None,
                ) -> tuple[np.ndarray, object | None]:
        """Physical commands ``(N, n)`` for physical signals ``(N, len(signals))``."""
        raise NotImplementedError

    def _start_rows(self, state, episode_start, n_rows):
        return state

    def __repr__(self):
        return f"{type(self).__name__}({self.name!r} on {self.env_id})"

    # ---------------------------------------------------------------- pickling
    def __getstate__(self) -> dict:
        memo: dict[int, _SavedSystem] = {}
        return {k: _save_systems(v, memo) for k, v in self.__dict__.items()}

    def __setstate__(self, state: dict) -> None:
        memo: dict[int, object] = {}
        self.__dict__.update({k: _load_systems(v, memo) for k, v in state.items()})


@dataclasses.dataclass(frozen=True)
class _SavedSystem:
    """A ``control.StateSpace`` as plain data (what pickle can store)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float | bool | None
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    states: tuple[str, ...]
    name: str


def _save_systems(value: object, memo: dict[int, _SavedSystem]) -> object:
    """``value`` with every ``control.StateSpace`` in it (itself, or in a list, tuple,
    dict or dataclass, recursively) replaced by a :class:`_SavedSystem`; containers
    without one are returned as they are.  ``memo`` maps ``id(system)`` to its record,
    so that a system held twice comes back as one object."""
    import control as ct
    # (exactly StateSpace: a subclass, such as an interconnection, would come back as a
    # plain StateSpace, losing what it adds; it fails to pickle instead, visibly)
    if type(value) is ct.StateSpace:
        if id(value) not in memo:
            memo[id(value)] = _SavedSystem(
                *(np.array(m, dtype=float) for m in (value.A, value.B, value.C, value.D)),
                value.dt, tuple(value.input_labels), tuple(value.output_labels),
                tuple(value.state_labels), value.name)
        return memo[id(value)]
    return _map_containers(value, lambda v: _save_systems(v, memo))


def _load_systems(value: object, memo: dict[int, object]) -> object:
    """The inverse of :func:`_save_systems`."""
    import control as ct
    if isinstance(value, _SavedSystem):
        if id(value) not in memo:
            memo[id(value)] = ct.ss(value.A, value.B, value.C, value.D, value.dt,
                                    inputs=list(value.inputs), outputs=list(value.outputs),
                                    states=list(value.states), name=value.name)
        return memo[id(value)]
    return _map_containers(value, lambda v: _load_systems(v, memo))


def _map_containers(value: object, f: Callable[[object], object]) -> object:
    """``f`` applied to the items of a list, tuple or dict or the fields of a dataclass
    instance; the same object back when ``f`` changes none of them."""
    if type(value) in (list, tuple):
        items = [f(v) for v in value]
        if all(a is b for a, b in zip(items, value)):
            return value
        return type(value)(items)
    if type(value) is dict:
        items = {k: f(v) for k, v in value.items()}
        if all(items[k] is v for k, v in value.items()):
            return value
        return items
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {fl.name: getattr(value, fl.name) for fl in dataclasses.fields(value)}
        changed = {k: f(v) for k, v in fields.items()}
        changed = {k: v for k, v in changed.items() if v is not fields[k]}
        if not changed:
            return value
        # (a shallow copy with the fields set, not dataclasses.replace: that runs
        # __init__ and __post_init__ again, and cannot set init=False fields)
        new = copy.copy(value)
        for k, v in changed.items():
            object.__setattr__(new, k, v)  # (frozen dataclasses too)
        return new
    return value


class LinearPolicy(Policy):
    """A continuous linear controller ``u = K(s) y`` run discretised at ``control_dt``
    (:data:`DISCRETISATION`), one controller state per batch row.

    ``controller``: ``control.StateSpace`` with inputs named like the signals read and
    outputs ``u1..un`` in the units of ``linear_model()``'s inputs.  A state-less
    controller (a gain) needs no discretisation.  ``state=None`` keeps the rows' states
    inside the policy (``reset()`` zeroes them); pass ``state`` to manage them yourself.
    """

    def __init__(self, env: gym.Env, controller: ct.StateSpace, dt: float | None = None):
        super().__init__(env, controller.input_labels)
        self._sys = controller
        dt = env.unwrapped.control_dt if dt is None else dt
        if controller.nstates:
            d = controller.sample(dt, method=DISCRETISATION)
            self._A, self._B, self._C, self._D = (np.asarray(m, dtype=float)
                                                  for m in (d.A, d.B, d.C, d.D))
        else:
            self._A = np.zeros((0, 0))
            self._B = np.zeros((0, len(self.signals)))
            self._C = np.zeros((self.n_actuators, 0))
            self._D = np.asarray(controller.D, dtype=float)
        self._state = None

    def linear_controller(self) -> ct.StateSpace:
        """The continuous ``control.StateSpace`` (inputs: signal names, outputs u1..un)."""
        return self._sys

    def reset(self) -> None:
        """Zero the controller states the policy keeps for its rows (those of a
        ``state`` passed to :meth:`predict` are the caller's)."""
        self._state = None

    def _start_rows(self, state, episode_start, n_rows):
        nc = self._A.shape[0]
        if state is not None and np.shape(state) != (n_rows, nc):
            raise ValueError(f"state must have shape ({n_rows}, {nc}) (one controller state "
                             f"per observation row), got {np.shape(state)}")
        if state is None:  # the policy keeps the rows' states (a new batch size: fresh)
            state = self._state
            if state is None or state.shape != (n_rows, nc):
                state = np.zeros((n_rows, nc))
        state = np.array(state, dtype=float)
        if episode_start is not None:
            state[np.asarray(episode_start, dtype=bool).reshape(-1)] = 0.0
        return state

    def command(self, signals: np.ndarray, state: object | None,
                ) -> tuple[np.ndarray, np.ndarray | None]:
        """Commands ``u = C x + D y`` ``(N, n)`` for physical signals ``y``
        ``(N, len(signals))`` and controller states ``x`` ``(N, nc)`` (``state``, as
        ``predict`` prepared it), and the states one control step on (``None`` for a
        state-less controller)."""
        u = signals @ self._D.T + state @ self._C.T
        new = state @ self._A.T + signals @ self._B.T
        self._state = new
        return u, (new if new.shape[1] else None)


def disturbance_inputs(model: ct.StateSpace, n_actuators: int) -> list[str]:
    """The inputs of a ``linear_model()`` that are not actuator commands ``u1..un``: the
    roads and the body loads, which stay inputs when a controller closes the loop."""
    commands = {f"u{i + 1}" for i in range(n_actuators)}
    return [i for i in model.input_labels if i not in commands]


def closed_loop(env: gym.Env, controller: ct.StateSpace,
                params: Mapping[str, float] | None = None) -> ct.StateSpace:
    """The env's ``linear_model(params)`` with a ``linear_controller()`` (inputs: signal
    names, outputs ``u1..un``) in the loop, closed by name: inputs the roads and loads
    (:func:`disturbance_inputs`), outputs the model's."""
    import control as ct
    G = env.unwrapped.linear_model(params)
    ins, outs = disturbance_inputs(G, env.unwrapped.n_actuators), list(G.output_labels)
    cl = ct.interconnect([G, controller], inplist=ins, outlist=outs, inputs=ins,
                         outputs=outs, check_unused=False)
    return ct.ss(cl.A, cl.B, cl.C, cl.D, inputs=ins, outputs=outs)


class _Predictor(Protocol):
    """What :func:`rollout` runs: Stable-Baselines3's ``predict`` and a ``reset`` (a
    :class:`Policy`, or a loaded agent; the state is the policy's own)."""

    def predict(self, observation: np.ndarray, state: Any = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True,
                ) -> tuple[np.ndarray, Any]: ...

    def reset(self) -> None: ...


def rollout(policy: _Predictor, env: gym.Env, seed: int | None = None,
            options: dict[str, Any] | None = None, record: Sequence[str] = ()) -> dict:
    """One episode of ``policy`` on ``env`` (a single env): ``return``, ``steps``, the
    summed reward ``terms``, the episode's ``metrics`` (``info["episode_metrics"]``),
    the last ``info``, and for each name in ``record`` the array of that ``info`` signal
    over the steps."""
    obs, _ = env.reset(seed=seed, options=options)
    policy.reset()
    total, steps, terms, rec = 0.0, 0, {}, {k: [] for k in record}
    done, state = False, None
    while not done:
        # (the state is carried for recurrent agents; a dynamic baseline gets back the
        # controller state it returned, the one it would otherwise keep itself)
        action, state = policy.predict(obs, state=state, episode_start=np.array([steps == 0]))
        obs, r, term, trunc, info = env.step(action)
        total += r
        steps += 1
        for k, v in info["reward_terms"].items():
            terms[k] = terms.get(k, 0.0) + v
        for k in record:
            rec[k].append(info[k])
        done = term or trunc
    return {"return": total, "steps": steps, "terms": terms,
            "metrics": info["episode_metrics"], "info": info,
            **{k: np.array(v) for k, v in rec.items()}}
