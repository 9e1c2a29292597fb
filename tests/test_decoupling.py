"""Seed 002 decoupling: simple half car (Table II) and symmetric full car (Tables III, IV)."""

import numpy as np
import pytest

from suspension_env.physics import (
    FullCarParams,
    HalfCarParams,
    IdealForce,
    IdealForceParams,
    SharpActuator,
    SharpParams,
    build_linear_model,
    get_parameter_set,
)
from suspension_env.physics.decoupling import (
    L_f1,
    L_f2,
    L_h,
    bounce_pitch_half_car,
    half_car_quarter_cars,
    is_simple_half_car,
    roll_warp_half_car,
    roll_warp_quarter_cars,
)

W = 2 * np.pi * np.array([0.3, 1.2, 4.0, 11.0, 25.0])
SHARP = (SharpActuator(), SharpParams(wn=100.0, delta=0.7071))


def _simple_half_car():
    lf, lr, r = 1.1, 1.54, 1.54 / 1.1  # Eq. (31): every front/rear ratio equals lr/lf
    return HalfCarParams(M=1200.0, I=1700.0, lf=lf, lr=lr, mu_f=40.0 * r, mu_r=40.0,
                         k_f=20000.0 * r, k_r=20000.0, c_f=3000.0 * r, c_r=3000.0,
                         kt_f=200000.0 * r, kt_r=200000.0)


def _resp(model, inputs, outputs, combo):
    """Frequency response to the input combination ``combo`` (weights on ``inputs``)."""
    h = model.select(inputs=inputs, outputs=outputs).freqresp(W)
    return np.einsum("oiw,i->ow", h, np.asarray(combo, dtype=float))


def test_simple_half_car_splits_into_two_quarter_cars():
    hc = _simple_half_car()
    assert is_simple_half_car(hc)
    bounce, rot = half_car_quarter_cars(hc)
    half = build_linear_model(hc, *SHARP)
    inv = np.linalg.inv(L_h(hc.lf, hc.lr))  # [x_f, x_r] = inv @ [x_b, x_rho]
    for qc, col, out in ((bounce, 0, "z"), (rot, 1, "pitch")):
        q = build_linear_model(qc, *SHARP)
        for src in ("zr", "u"):
            h_half = _resp(half, [f"{src}1", f"{src}2"], [out], inv[:, col])[0]
            h_q = q.select(inputs=[f"{src}1"], outputs=["z"]).freqresp(W)[0, 0]
            assert h_half == pytest.approx(h_q, rel=1e-9)
        # and the other mode is not excited at all
        other = "pitch" if out == "z" else "z"
        leak = _resp(half, ["zr1", "zr2"], [other], inv[:, col])[0]
        assert np.abs(leak).max() < 1e-9 * np.abs(h_half).max()


def test_non_simple_half_car_couples():
    hc = _simple_half_car().replace(k_f=30000.0)
    assert not is_simple_half_car(hc)
    with pytest.raises(ValueError, match="not simple"):
        half_car_quarter_cars(hc)
    half = build_linear_model(hc, *SHARP)
    inv = np.linalg.inv(L_h(hc.lf, hc.lr))
    leak = _resp(half, ["zr1", "zr2"], ["pitch"], inv[:, 0])[0]
    assert np.abs(leak).max() > 1e-3


def _full(p, act=SHARP):
    return build_linear_model(p, *act)


@pytest.mark.parametrize("which", ["seed002", "asym"])
def test_symmetric_full_car_splits_into_bounce_pitch_and_roll_warp(which, asym_full_car):
    fc = get_parameter_set("seed002_fullcar_sharp").plant if which == "seed002" else \
        asym_full_car
    full = _full(fc)
    Linv = np.linalg.inv(L_f1())  # x_wheels = Linv @ [b_f, b_r, rho_f, rho_r]
    wheels_zr = ["zr1", "zr2", "zr3", "zr4"]
    wheels_u = ["u1", "u2", "u3", "u4"]
    bp = build_linear_model(bounce_pitch_half_car(fc), *SHARP)
    for k in range(2):  # bounce inputs at the front (k=0) or rear (k=1) axle
        combo = Linv[:, k]
        for src_full, src_half in ((wheels_zr, f"zr{k + 1}"), (wheels_u, f"u{k + 1}")):
            h_full = _resp(full, src_full, ["z", "pitch", "roll"], combo)
            h_half = bp.select([src_half], ["z", "pitch"]).freqresp(W)[:, 0]
            assert h_full[:2] == pytest.approx(h_half, rel=1e-9)
            assert np.abs(h_full[2]).max() < 1e-9 * np.abs(h_full[0]).max()
    rw = build_linear_model(roll_warp_half_car(fc), *SHARP)
    signs = [1.0, -1.0]  # Table III: z_u2, z_r2, u2 of the roll/warp half car are -(x)_rho_r
    for k in range(2):
        combo = Linv[:, 2 + k] * signs[k]
        for src_full, src_half in ((wheels_zr, f"zr{k + 1}"), (wheels_u, f"u{k + 1}")):
            h_full = _resp(full, src_full, ["z", "pitch", "roll"], combo)
            h_half = rw.select([src_half], ["roll"]).freqresp(W)[0, 0]
            assert h_full[2] == pytest.approx(h_half, rel=1e-9)
            assert np.abs(h_full[:2]).max() < 1e-9 * np.abs(h_full[2]).max()


def test_seed002_section6_coefficients_computed():
    fc = get_parameter_set("seed002_fullcar_sharp").plant
    bp = bounce_pitch_half_car(fc)
    # Section VI-A: m1 = m2 = 100 kg, k = 40 kN/m, c = 10 kNs/m, kt = 500 kN/m
    assert (bp.mu_f, bp.k_f, bp.c_f, bp.kt_f) == (100.0, 40000.0, 10000.0, 500000.0)
    assert (bp.M, bp.I, bp.lf, bp.lr) == (1600.0, 1000.0, 1.15, 1.35)
    roll, warp = roll_warp_quarter_cars(fc)
    # Section VI-B: roll quarter car 450 kg, 112.5 kg, 45 kN/m, 11.25 kNs/m, 562.5 kN/m
    assert (roll.ms, roll.mu, roll.ks, roll.cs, roll.kt) == pytest.approx(
        (450.0, 112.5, 45000.0, 11250.0, 562500.0))
    # Section VI-C: warp 200 kg, 80 kN/m, 20 kNs/m, 1000 kN/m
    assert (warp.mu[0], warp.k[0], warp.c[0], warp.kt[0]) == pytest.approx(
        (200.0, 80000.0, 20000.0, 1e6))


def test_roll_quarter_car_reproduces_full_car_roll():
    fc = get_parameter_set("seed002_fullcar_sharp").plant
    roll, warp = roll_warp_quarter_cars(fc)
    full = _full(fc)
    # (zr)_roll = r, (zr)_warp = 0  ->  rho = L_f2^-1 [0, 1], wheels = L_f1^-1 [0, 0, rho]
    rho = np.linalg.solve(L_f2(fc.tf, fc.tr), [0.0, 1.0])
    wheels = np.linalg.solve(L_f1(), np.r_[0.0, 0.0, rho])
    h_full = _resp(full, ["zr1", "zr2", "zr3", "zr4"], ["roll"], wheels)[0]
    h_q = build_linear_model(roll, *SHARP).select(["zr1"], ["z"]).freqresp(W)[0, 0]
    assert h_full == pytest.approx(h_q, rel=1e-9)
    # warp road input: body does not move at all; wheel warp follows the warp quarter car
    rho = np.linalg.solve(L_f2(fc.tf, fc.tr), [1.0, 0.0])
    wheels = np.linalg.solve(L_f1(), np.r_[0.0, 0.0, rho])
    h = _resp(full, ["zr1", "zr2", "zr3", "zr4"], ["z", "pitch", "roll", "zu1", "zu2", "zu3",
                                                    "zu4"], wheels)
    assert np.abs(h[:3]).max() < 1e-9
    zu_warp = np.einsum("i,iw->w", (L_f2(fc.tf, fc.tr) @ L_f1()[2:])[0], h[3:])
    hw = build_linear_model(warp, IdealForce(), IdealForceParams()).select(
        ["zr1"], ["zu1"]).freqresp(W)[0, 0]
    assert zu_warp == pytest.approx(hw, rel=1e-9)


def test_roll_warp_split_needs_simplicity():
    fc = get_parameter_set("seed002_fullcar_sharp").plant.replace(k_f=30000.0)
    with pytest.raises(ValueError, match="Eq. \\(51\\)"):
        roll_warp_quarter_cars(fc)
    assert isinstance(fc, FullCarParams)
