"""Long-running checks: ``python -m pytest -m slow``."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from suspension_env.physics import MRDamper, MRDamperParams, get_parameter_set, simulate
from suspension_env.physics.metrics import a_w_rms, road_response_rms, weighted_acceleration
from suspension_env.physics.road import RoadInput, iso8608_tracks

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("corner", range(8))
def test_every_seed000_corner_time_vs_frequency_domain(corner):
    pset = get_parameter_set("seed000_halfcar_mr")
    values = pset.corners()[corner]
    m = pset.linear_model(values)
    V, fs = 20.0, 1000.0
    spec = road_response_rms(m, ["z_acc", "pitch_acc"], pset.params(values)[0], V, "C",
                             weighting="Wk")
    road = RoadInput.for_plant(pset.plant, iso8608_tracks(np.random.default_rng(corner), "C",
                                                          tracks=1, n_waves=1500))
    t = np.arange(0, 300.0, 1 / fs)
    u = np.zeros((len(m.inputs), t.size))
    u[m.input_index(["zr1", "zr2"])] = road.time_series(t, V)
    _, y = simulate(m, u, 1 / fs)
    for name in ("z_acc", "pitch_acc"):
        aw = a_w_rms(weighted_acceleration(y[m.output_index(name)[0]], fs)[int(5 * fs):])
        assert aw == pytest.approx(spec[name], rel=0.05)


P = MRDamperParams(tau=0.02, f_max=2500.0, c_min=300.0, c_max=6000.0)


@settings(max_examples=20000, deadline=None)
@given(u=st.floats(-1e7, 1e7), v=st.floats(-10.0, 10.0), F=st.floats(-2500.0, 2500.0))
def test_semi_active_maps_many_examples(u, v, F):
    assert float(MRDamper.project_command(u, v, P)) * v <= 0.0
    assert float(MRDamper.delivered_force(F, v)) * v <= 0.0
