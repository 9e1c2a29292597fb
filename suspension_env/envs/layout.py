"""The compiled step's data layout, generated in one place from named lists.

The kernel (:mod:`~suspension_env.envs._kernels`) works on flat arrays: per car ``P``
(the episode's matrices and constants), ``x``, ``y``, ``out`` (what a step returns) and
``acc`` (the episode's running sums); per env id ``L`` (index blocks) and ``K`` (float
constants).  :func:`build_layout` lays them out from the car's signal names and the
task's lists (the reward :data:`~suspension_env.envs.rewards.TERMS`, the episode
:data:`~suspension_env.envs.rewards.METRICS`, the observation's sources) and returns a
:data:`KernelLayout`, a named tuple of every offset: the kernel, the single env, the
vector env and the renderer read the arrays by these names (``out[lay.o_code]``,
``out[lay.o_terms:lay.o_obs]``, ``acc[lay.a_travel_rms + i]``), never by number.  A
term or metric the car does not have (pitch on a quarter car) has offset -1.

``P``: ``[MT (nz x nm) | CT (nx x ny) | DT ((n + nr) x ny) | u_lim | kt (n) | ct (n) |
static tire loads (n) | episode signals]``, ``nm`` and ``ny`` padded with zero columns
(:func:`padded`).  ``L``: the per-corner indices into ``y`` (or ``x``) of the lag-force
states (MR), strut velocities, deflections, tire deflections, wheel velocities,
actuator forces, then per observation entry its kind (:data:`OBS_OUTPUT`,
:data:`OBS_STATE`, :data:`OBS_EPISODE`) and its index.  ``K``: working space, force
scale, power scale, bump stop, observation bound, the reward weights (one per present
term, in ``out``'s order), the observation scales.  ``out``: reward, largest |defl|,
termination code, the semi-active projection's removed commands (first physics step,
any), the terms, the observation.
"""

from __future__ import annotations

import zlib
from collections import namedtuple
from collections.abc import Sequence

import numpy as np

from .rewards import METRICS, TERMS, Metric, Term

__all__ = ["LAYOUT_CHECK", "LAYOUT_DTYPE", "OBS_EPISODE", "OBS_OUTPUT", "OBS_STATE",
           "TERMINATIONS", "KernelLayout", "build_layout", "constants", "kernel_layout",
           "kernel_record", "padded"]

#: kinds of an observation entry's source (the layout's ``l_obs_kind`` block): an
#: output ``y[j]``, a state ``x[j]`` (the ``"full_state"`` preset), an episode signal
#: ``P[p_episode + j]`` (``speed``, ``road_class``)
OBS_OUTPUT, OBS_STATE, OBS_EPISODE = 0, 1, 2
PAD = 8  #: row lengths of MT, CT, DT are padded (zeros) to a multiple of this
#: the ways an episode ends early, by the code the kernel writes to ``out[lay.o_code]``
#: (0: none), checked in this order: an output not finite; a strut past the bump stop;
#: an observation beyond the bound (the linear model no longer describes the car)
TERMINATIONS = ("numerical_blowup", "bump_stop", "observation_out_of_range")

_FIELDS = (
    # dimensions: states, actuators (corners), road/load inputs, outputs (padded), MR
    # (0/1), MT's columns (padded) and rows
    "nx", "n", "nr", "ny", "mr", "nm", "nz",
    # P: where CT, DT, u_lim, kt, ct, the static tire loads and the episode signals start
    "p_ct", "p_dt", "p_u_lim", "p_kt", "p_ct_tire", "p_static", "p_episode", "p_size",
    # single outputs (index in y; -1: absent)
    "y_wk", "y_pitch_acc", "y_roll_acc",
    # L: the per-corner index blocks, the observation's kinds and indices
    "l_force_state", "l_defl_vel", "l_defl", "l_tire", "l_zu_vel", "l_fa", "l_obs_kind",
    "l_obs_index", "n_obs",
    # K
    "k_ws", "k_fa_scale", "k_power_scale", "k_bump_stop", "k_obs_bound", "k_weights",
    "k_obs_scale", "k_size",
    # out
    "o_reward", "o_max_defl", "o_code", "o_refused", "o_removed", "o_terms", "o_obs",
    "o_size",
    # acc
    "a_steps", "a_size",
)
#: every offset of the kernel's arrays by name: the fields above, then ``t_<term>`` (the
#: term's slot among the terms: ``out[o_terms + t]``, weight ``K[k_weights + t]``) and
#: ``a_<metric>`` (its first running sum in ``acc``) for every term and metric
KernelLayout = namedtuple("KernelLayout", _FIELDS + tuple(f"t_{t.name}" for t in TERMS)
                          + tuple(f"a_{m.name}" for m in METRICS))
#: the layout's fields as a record: the kernel reads ``lay.<field>`` by name from it
LAYOUT_DTYPE = np.dtype([(name, np.int64) for name in KernelLayout._fields])
#: a fingerprint of the field names in order, the last entry of :func:`kernel_layout`'s
#: array: a kernel compiled and cached for another field list (numba's cache tracks the
#: kernel's own source file only) raises instead of reading the wrong offsets
LAYOUT_CHECK = zlib.crc32(",".join(KernelLayout._fields).encode())


def kernel_layout(lay: KernelLayout) -> np.ndarray:
    """``lay`` as the kernels take it: its fields as an int64 array, then
    :data:`LAYOUT_CHECK` (the kernel views the fields as a :data:`LAYOUT_DTYPE` record,
    ``_kernels._record``).  Why not the named tuple or the record itself: numba types a
    tuple argument element by element on every call (4.7 us for ~60 ints, a fifth of a
    single env's step) and a structured array by its dtype's ~60 fields (1.1 us); an
    int64 array costs ~0.1 us."""
    return np.array([*lay, LAYOUT_CHECK], dtype=np.int64)


def kernel_record(lay: KernelLayout) -> np.ndarray:
    """``lay`` as the vector env's parallel step takes it: a one-element
    :data:`LAYOUT_DTYPE` array (read inside the ``prange`` body; its ~1 us of typing is
    paid once per step of all the cars)."""
    return np.array([tuple(lay)], dtype=LAYOUT_DTYPE)


def padded(m: int) -> int:
    """``m`` rounded up to a multiple of :data:`PAD`: the inner loops then have no scalar
    remainder (measured: a 44 x 30 product 1.5x slower than a 44 x 32 one)."""
    return -(-m // PAD) * PAD


def build_layout(nx: int, n: int, nr: int, ny: int, mr: bool, signals: dict[str, int],
                 force_states: Sequence[int], obs_sources: Sequence[tuple[int, int]],
                 terms: Sequence[Term], metrics: Sequence[Metric],
                 n_episode: int) -> tuple[KernelLayout, np.ndarray]:
    """The layout and the int array ``L`` of a car: ``signals`` maps output names to
    their index in ``y``; ``force_states`` are the MR lag-force states (empty
    otherwise); ``obs_sources`` the observation's ``(kind, index)``; ``terms`` and
    ``metrics`` those the car has; ``n_episode`` the number of episode signals in ``P``."""
    off = {"nx": nx, "n": n, "nr": nr, "ny": padded(ny), "mr": int(mr)}
    off["nm"] = nm = padded(nx + n if mr else nx)
    off["nz"] = nz = nx + n + (2 * nr if mr else nr)
    _lay_out(off, "p_size", nz * nm, [  # (MT first, from 0)
        ("p_ct", nx * off["ny"]), ("p_dt", (n + nr) * off["ny"]), ("p_u_lim", 1),
        ("p_kt", n), ("p_ct_tire", n), ("p_static", n), ("p_episode", n_episode)])
    for name, sig in (("y_wk", "z_acc_wk"), ("y_pitch_acc", "pitch_acc"),
                      ("y_roll_acc", "roll_acc")):
        off[name] = signals.get(sig, -1)
    corner = {"l_defl_vel": "defl{}_vel", "l_defl": "defl{}", "l_tire": "tire{}",
              "l_zu_vel": "zu{}_vel", "l_fa": "Fa{}"}
    index = [*(force_states if mr else [0] * n)]
    off["l_force_state"] = 0
    for name, pattern in corner.items():
        off[name] = len(index)
        index += [signals[pattern.format(i + 1)] for i in range(n)]
    off["n_obs"] = len(obs_sources)
    off["l_obs_kind"] = len(index)
    index += [kind for kind, _ in obs_sources]
    off["l_obs_index"] = len(index)
    index += [j for _, j in obs_sources]
    one = [("k_ws", 1), ("k_fa_scale", 1), ("k_power_scale", 1), ("k_bump_stop", 1),
           ("k_obs_bound", 1)]
    _lay_out(off, "k_size", 0, [*one, ("k_weights", len(terms)),
                                ("k_obs_scale", len(obs_sources))])
    one = [("o_reward", 1), ("o_max_defl", 1), ("o_code", 1), ("o_refused", 1),
           ("o_removed", 1)]
    _lay_out(off, "o_size", 0, [*one, ("o_terms", len(terms)), ("o_obs", len(obs_sources))])
    slot = {t.name: j for j, t in enumerate(terms)}
    for t in TERMS:
        off[f"t_{t.name}"] = slot.get(t.name, -1)
    have = {m.name for m in metrics}
    _lay_out(off, "a_size", 0, [("a_steps", 1)] + [
        (f"a_{m.name}", n if m.per_corner else 1) for m in METRICS if m.name in have])
    for m in METRICS:
        off.setdefault(f"a_{m.name}", -1)
    return KernelLayout(**off), np.array(index, dtype=np.int64)


def _lay_out(off: dict[str, int], size_name: str, start: int,
             blocks: Sequence[tuple[str, int]]) -> None:
    """Lay ``blocks`` (name, length) out one after the other from ``start``: each name's
    offset into ``off``, the end into ``off[size_name]``."""
    at = start
    for name, size in blocks:
        off[name] = at
        at += size
    off[size_name] = at


def constants(lay: KernelLayout, terms: Sequence[Term], weights: dict[str, float],
              ws: float, fa_scale: float, bump_stop: float, obs_bound: float,
              obs_scale: np.ndarray) -> np.ndarray:
    """The float constants ``K`` (shared by every car of an env)."""
    K = np.zeros(lay.k_size)
    K[lay.k_ws], K[lay.k_fa_scale], K[lay.k_bump_stop], K[lay.k_obs_bound] = (
        ws, fa_scale, bump_stop, obs_bound)
    K[lay.k_power_scale] = fa_scale * 1.0  # [W]: the force scale at 1 m/s
    K[lay.k_weights:lay.k_weights + len(terms)] = [weights[t.name] for t in terms]
    K[lay.k_obs_scale:lay.k_obs_scale + lay.n_obs] = obs_scale
    return K
