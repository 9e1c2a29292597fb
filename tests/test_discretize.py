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
def test_compiled_zoh_transition_power_and_steady_state_match_scipy_and_numpy():
    """The reset's compiled held-input step (``_expm.zoh_transition``: Higham 2005 on
    the top rows of Van Loan's block), its powers and the steady state agree with
    ``scipy.linalg.expm`` of the full block, ``np.linalg.matrix_power`` and
    ``np.linalg.solve`` to rounding: on every env's block (a few parameter draws each,
    as a reset builds it) and on random blocks over the norms that pick each Pade
    order and the scaling."""
    import gymnasium as gym

    import suspension_env  # noqa: F401  (registers the ids)
    from suspension_env.envs import ENV_SPECS
    from suspension_env.envs._expm import steady_state, transition_power, zoh_transition

    tops = []  # [A dt, B dt]
    for env_id in ENV_SPECS:
        env = gym.make(env_id)
        for seed in range(3):
            env.reset(seed=seed)
            tops.append(env.unwrapped.sim._block.copy())  # (the last draw's block)
    rng = np.random.default_rng(0)
    for nx, nu in ((3, 1), (12, 5), (30, 9)):
        for norm in (1e-3, 0.1, 0.5, 2.0, 5.0, 20.0):  # (the env's blocks: ~1-10)
            T = rng.standard_normal((nx, nx + nu))
            tops.append(T * norm / np.abs(T).sum(axis=0).max())
    for T in tops:
        nx, nc = T.shape
        full = np.zeros((nc, nc))
        full[:nx] = T
        E = expm(full)
        assert np.allclose(E[nx:], np.eye(nc)[nx:], rtol=0, atol=1e-14)  # (left out)
        scale = np.abs(E[:nx]).max()
        AB = zoh_transition(T)
        assert np.allclose(AB, E[:nx], rtol=1e-12, atol=1e-13 * scale)
        for k in (1, 2, 7, 50, 64):
            ref = np.linalg.matrix_power(E, k)[:nx]
            # (the steps' rounding, ~1e-15, compounds over k products: ~1e-12 at 50)
            assert np.allclose(transition_power(AB, k), ref, rtol=1e-10,
                               atol=1e-11 * np.abs(ref).max())
    T = tops[0]  # QuarterCarMR: one command, a road height and a load
    AB, nx = zoh_transition(T), T.shape[0]
    r = np.array([0.03, 150.0])
    x = np.linalg.solve(np.eye(nx) - AB[:, :nx], AB[:, nx + 1:] @ r)
    assert np.allclose(steady_state(AB, 1, r), x, rtol=1e-10, atol=1e-14)
