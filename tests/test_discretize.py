"""Exact discretisation."""

import control as ct
import numpy as np
import pytest
from scipy.linalg import expm
from scipy.signal import cont2discrete

from suspension_env.physics import get_parameter_set, simulate, zoh


@pytest.fixture(params=["seed000_halfcar_mr", "seed001_quarter_motor", "seed002_fullcar_sharp"])
def model(request):
    return get_parameter_set(request.param).linear_model()


@pytest.mark.parametrize("dt", [1e-4, 1e-3, 0.01])
def test_zoh_is_exact_against_expm_and_scipy(model, dt):
    Ad, Bd = zoh(model.A, model.B, dt)
    assert np.allclose(Ad, expm(model.A * dt), rtol=1e-10, atol=1e-12)
    ref = cont2discrete((model.A, model.B, model.C, model.D), dt, method="zoh")
    assert np.allclose(Bd, ref[1], rtol=1e-9, atol=1e-14)
    sysd = ct.sample_system(model.to_statespace(), dt, "zoh")
    assert np.allclose(Bd, sysd.B, rtol=1e-9, atol=1e-14)


def test_semigroup_property(model):
    Ad1, Bd1 = zoh(model.A, model.B, 1e-3)
    Ad2, Bd2 = zoh(model.A, model.B, 2e-3)
    assert np.allclose(Ad1 @ Ad1, Ad2, atol=1e-12)
    assert np.allclose(Ad1 @ Bd1 + Bd1, Bd2, rtol=1e-9, atol=1e-14)


def test_simulation_independent_of_step_for_staircase_input():
    m = get_parameter_set("seed000_halfcar_mr").linear_model()
    # a staircase with 10 ms stairs, simulated at 1 ms and 10 ms, must agree exactly
    rng = np.random.default_rng(1)
    stairs = rng.normal(size=(len(m.inputs), 50)) * np.r_[100, 100, 0.01, 0.01, 0, 0][:, None]
    x_fine, _ = simulate(m, np.repeat(stairs, 10, axis=1), 1e-3)
    x_coarse, _ = simulate(m, stairs, 1e-2)
    assert np.allclose(x_fine[:, ::10], x_coarse, rtol=1e-8, atol=1e-12)


def test_bad_dt_and_inputs():
    m = get_parameter_set("seed002_quarter_sharp").linear_model()
    for bad in (0.0, -1e-3, float("nan")):
        with pytest.raises(ValueError, match="dt must be"):
            zoh(m.A, m.B, bad)
    with pytest.raises(ValueError, match="shape"):
        simulate(m, np.zeros((2, 10)), 1e-3)
    u = np.zeros((3, 10))
    u[0, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        simulate(m, u, 1e-3)


# ---------------------------------------------------------------- compiled expm, power
def test_compiled_expm_and_power_match_scipy_and_numpy():
    """The reset's compiled ``expm`` (Higham 2005) and matrix power agree with
    ``scipy.linalg.expm`` and ``np.linalg.matrix_power`` to rounding: on every env's
    Van Loan block (a few parameter draws each, as a reset builds it) and on random
    matrices over the norms that pick each Pade order and the scaling."""
    import gymnasium as gym

    import suspension_env  # noqa: F401  (registers the ids)
    from suspension_env.envs import ENV_SPECS
    from suspension_env.envs._expm import expm as compiled_expm
    from suspension_env.envs._expm import power, steady_state

    blocks = []
    for env_id in ENV_SPECS:
        env = gym.make(env_id)
        for seed in range(3):
            env.reset(seed=seed)
            blocks.append(env.unwrapped.sim._block.copy())  # (the last draw's block)
    rng = np.random.default_rng(0)
    for n in (3, 12, 35):
        for norm in (1e-3, 0.1, 0.5, 2.0, 5.0, 20.0):  # (the blocks: ~1-10)
            A = rng.standard_normal((n, n))
            blocks.append(A * norm / np.abs(A).sum(axis=0).max())
    for A in blocks:
        ref = expm(A)
        assert np.allclose(compiled_expm(A), ref, rtol=1e-12, atol=1e-13 * np.abs(ref).max())
    E = expm(blocks[0])
    nx = blocks[0].shape[0] - 3  # (QuarterCarMR: a command, a road height, a load)
    AB = E[:nx]
    r = np.array([0.03, 150.0])
    x = np.linalg.solve(np.eye(nx) - AB[:, :nx], AB[:, nx + 1:] @ r)
    assert np.allclose(steady_state(np.ascontiguousarray(AB), 1, r), x, rtol=1e-12,
                       atol=1e-15)
    for k in (1, 2, 7, 10, 50, 64):
        ref = np.linalg.matrix_power(E, k)
        assert np.allclose(power(E, k), ref, rtol=1e-12, atol=1e-14 * np.abs(ref).max())
