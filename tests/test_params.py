"""Parameter dataclasses, uncertainty sets and named parameter sets."""

import math

import numpy as np
import pytest

from suspension_env.physics import (
    PARAMETER_SETS,
    DCMotorParams,
    FullCarParams,
    HalfCarParams,
    IdealForceParams,
    MRDamperParams,
    QuarterCarParams,
    SharpParams,
    UncertainParameter,
    UncertaintySet,
    get_parameter_set,
)

from .conftest import HC, QC

GOOD = {
    QuarterCarParams: QC.as_dict(),
    HalfCarParams: HC.as_dict(),
    FullCarParams: get_parameter_set("seed002_fullcar_sharp").plant.as_dict(),
    MRDamperParams: MRDamperParams().as_dict(),
    SharpParams: SharpParams().as_dict(),
    IdealForceParams: IdealForceParams().as_dict(),
    DCMotorParams: get_parameter_set("seed001_quarter_motor").actuator_params.as_dict(),
}
MUST_BE_POSITIVE = {
    QuarterCarParams: ["ms", "mu", "ks", "kt"],
    HalfCarParams: ["M", "I", "lf", "lr", "mu_f", "mu_r", "k_f", "k_r", "kt_f", "kt_r"],
    FullCarParams: ["M", "I_pitch", "I_roll", "tf", "tr", "mu_f", "k_r", "kt_f"],
    MRDamperParams: ["tau", "f_max", "c_max"],
    SharpParams: ["wn", "delta", "e_max"],
    IdealForceParams: ["f_max"],
    DCMotorParams: ["Phi", "K_mc", "T_mc", "v_max"],
}
CASES = [(cls, f) for cls, fs in MUST_BE_POSITIVE.items() for f in fs]


@pytest.mark.parametrize("cls,field", CASES, ids=[f"{c.__name__}.{f}" for c, f in CASES])
@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "heavy", None])
def test_nonphysical_values_rejected_with_field_name(cls, field, bad):
    kw = dict(GOOD[cls])
    kw[field] = bad
    with pytest.raises(ValueError, match=rf"{cls.__name__}\.{field}"):
        cls(**kw)


@pytest.mark.parametrize("cls,field", [(QuarterCarParams, "cs"), (QuarterCarParams, "ct"),
                                       (HalfCarParams, "c_r"), (FullCarParams, "k_arb_f"),
                                       (MRDamperParams, "c_min"), (DCMotorParams, "I_d")])
def test_negative_damping_rejected_but_zero_allowed(cls, field):
    kw = dict(GOOD[cls])
    kw[field] = 0.0
    cls(**kw)
    kw[field] = -0.1
    with pytest.raises(ValueError, match=field):
        cls(**kw)


NOT_REAL = ["600", b"600", 600 + 0j, np.complex128(600.0), None, [600.0], (600.0,),
            np.array([600.0]), True, np.bool_(True), np.array("600"), {"value": 600.0}]


@pytest.mark.parametrize("bad", NOT_REAL, ids=repr)
def test_non_numbers_rejected_naming_owner_field_and_value(bad):
    # float("600") and float(600 + 0j).real would succeed: the type is what is checked
    kw = dict(QC.as_dict(), ms=bad)
    with pytest.raises(ValueError) as err:
        QuarterCarParams(**kw)
    assert str(err.value) == f"QuarterCarParams.ms must be a real number, got {bad!r}"


def test_numeric_strings_rejected_everywhere_a_parameter_enters():
    with pytest.raises(ValueError, match=r"HalfCarParams\.M must be a real number, got '800'"):
        HalfCarParams(**dict(HC.as_dict(), M="800"))
    with pytest.raises(ValueError, match=r"MRDamperParams\.tau must be a real number"):
        MRDamperParams(tau="0.02")
    pset = get_parameter_set("seed000_halfcar_mr")
    with pytest.raises(ValueError, match=r"HalfCarParams\.M must be a real number, got '600'"):
        pset.params({"M": "600"})
    with pytest.raises(ValueError, match=r"MRDamperParams\.tau .*got None"):
        pset.params({"tau": None})
    with pytest.raises(ValueError, match=r"HalfCarParams\.I .*got \(1100\+0j\)"):
        pset.params({"I": 1100 + 0j})
    with pytest.raises(ValueError, match=r"UncertainParameter\('M'\)\.low must be a real"):
        UncertainParameter("M", 700.0, "600", 800.0)
    with pytest.raises(ValueError, match=r"from_hardware\.R must be a real number"):
        DCMotorParams.from_hardware(J_r=1e-5, J_n=1e-5, P_l=0.02, K_T=0.1, K_E=0.1, R="1.2",
                                    L=1e-3)


@pytest.mark.parametrize("good", [np.float64(600.0), np.float32(600.0), np.int64(600),
                                  np.int32(600), 600, 600.0, np.array(600.0), np.array(600)],
                         ids=repr)
def test_real_numbers_of_any_numeric_type_accepted_as_float(good):
    p = QuarterCarParams(**dict(QC.as_dict(), ms=good))
    assert type(p.ms) is float and p.ms == 600.0
    plant, _ = get_parameter_set("seed000_halfcar_mr").params({"M": good})
    assert type(plant.M) is float and plant.M == 600.0


def test_values_are_normalised_to_float():
    p = QuarterCarParams(ms=250, mu=35, ks=12000, cs=4000, kt=150000)
    assert all(type(v) is float for v in p.as_dict().values())


def test_replace_rejects_unknown_field():
    with pytest.raises(ValueError, match="unknown parameter name.*'mass'"):
        QC.replace(mass=3.0)
    assert QC.replace(ms=310.0).ms == 310.0


def test_mr_bounds_order():
    with pytest.raises(ValueError, match="c_min must be <= c_max"):
        MRDamperParams(c_min=5000.0, c_max=1000.0)


def test_motor_constants_from_seed001_table1():
    # seed 001, Table 1 prints I_d = 2.4674 and Phi = 47.69: computed here from J, P_l, K_T
    m = get_parameter_set("seed001_quarter_motor").actuator_params
    assert m.I_d == pytest.approx(2.4674, abs=5e-5)
    assert m.Phi == pytest.approx(47.69, abs=5e-3)
    assert m.K_mc == pytest.approx(1 / 1.2)
    assert m.T_mc == pytest.approx(0.004 / 1.2)
    with pytest.raises(ValueError, match="P_l"):
        DCMotorParams.from_hardware(J_r=1e-5, J_n=1e-5, P_l=0.0, K_T=0.1, K_E=0.1, R=1, L=1e-3)


def test_uncertain_parameter_validation():
    with pytest.raises(ValueError, match="low <= nominal <= high"):
        UncertainParameter("M", 900.0, 600.0, 800.0)
    with pytest.raises(ValueError, match="distribution"):
        UncertainParameter("M", 700.0, 600.0, 800.0, distribution="gaussian")
    with pytest.raises(ValueError, match="duplicate"):
        UncertaintySet((UncertainParameter("M", 700, 600, 800),
                        UncertainParameter("M", 700, 650, 800)))
    p = UncertainParameter.relative("ks", 33984.0, 0.2)
    assert (p.low, p.high) == pytest.approx((0.8 * 33984.0, 1.2 * 33984.0))


def test_seed000_uncertainty_box_and_corners():
    pset = get_parameter_set("seed000_halfcar_mr")
    nominal = pset.values()
    assert (nominal["M"], nominal["I"], nominal["tau"]) == (800.0, 1275.0, 0.02)
    corners = pset.corners()
    assert len(corners) == 8
    assert {(c["M"], c["I"], c["tau"]) for c in corners} == {
        (m, i, t) for m in (600.0, 800.0) for i in (1100.0, 1300.0) for t in (0.018, 0.022)}
    for c in corners:  # every corner builds a stable plant
        assert np.all(np.linalg.eigvals(pset.linear_model(c).A).real < 0)


def test_seed001_uncertainty_matches_section_2():
    u = get_parameter_set("seed001_quarter_motor").uncertainty
    d = {"ms": 0.2, "ks": 0.2, "kt": 0.1, "cs": 0.2, "Phi": 0.2, "K_mc": 0.1, "T_mc": 0.2}
    for name, rel in d.items():
        p = u[name]
        assert p.high / p.nominal - 1 == pytest.approx(rel)
        assert 1 - p.low / p.nominal == pytest.approx(rel)


def test_sampling_reproducible_and_within_bounds():
    pset = get_parameter_set("seed001_quarter_motor")
    a = [pset.sample(np.random.default_rng(7)) for _ in range(2)]
    assert a[0] == a[1]
    b = pset.sample(np.random.default_rng(8))
    assert a[0] != b
    draws = [pset.sample(np.random.default_rng(s)) for s in range(200)]
    for name in pset.uncertainty.names:
        vals = np.array([d[name] for d in draws])
        p = pset.uncertainty[name]
        assert vals.min() >= p.low and vals.max() <= p.high
        assert vals.max() - vals.min() > 0.8 * (p.high - p.low)  # it really spreads
    with pytest.raises(ValueError, match="numpy.random.Generator"):
        pset.sample(np.random.RandomState(0))


def test_parameter_set_overrides():
    pset = get_parameter_set("seed000_halfcar_mr")
    plant, act = pset.params({"M": 600, "I": 1100, "tau": 0.018})
    assert (plant.M, plant.I, act.tau) == (600.0, 1100.0, 0.018)
    with pytest.raises(ValueError, match="unknown parameter name.*'mass'"):
        pset.params({"mass": 600})
    with pytest.raises(ValueError, match="HalfCarParams.M"):
        pset.params({"M": -600})
    with pytest.raises(ValueError, match="unknown parameter set 'nope'"):
        get_parameter_set("nope")


def test_statespace_has_named_signals():
    sys = get_parameter_set("seed000_halfcar_mr").statespace()
    assert sys.input_labels[:4] == ["u1", "u2", "zr1", "zr2"]
    assert sys.input_labels[4:] == ["Fs", "T_pitch"]
    for name in ["z", "pitch", "z_acc", "pitch_acc", "defl1", "defl2", "tire1", "tire2"]:
        assert name in sys.output_labels
    assert sys.state_labels[-2:] == ["F1", "F2"]


@pytest.mark.parametrize("name", sorted(PARAMETER_SETS))
def test_every_named_set_is_stable_and_documented(name):
    pset = PARAMETER_SETS[name]
    assert pset.source and pset.description
    for p in pset.uncertainty.parameters:
        assert p.source
    model = pset.linear_model()
    assert np.all(np.linalg.eigvals(model.A).real < 0)
    assert not math.isnan(model.A.sum())


def test_project_mr_sets_follow_seed000():
    from suspension_env.physics.decoupling import bounce_pitch_half_car
    hc = get_parameter_set("seed000_halfcar_mr").plant
    qc = get_parameter_set("quarter_mr").plant
    assert qc.ms == pytest.approx(hc.M * hc.lr / (hc.lf + hc.lr))
    assert (qc.mu, qc.ks, qc.cs, qc.kt, qc.ct) == (hc.mu_f, hc.k_f, hc.c_f, hc.kt_f, hc.ct_f)
    fc = get_parameter_set("fullcar_mr")
    bp = bounce_pitch_half_car(fc.plant)
    doubled = {k: 2 * v for k, v in hc.as_dict().items() if k not in ("lf", "lr")}
    assert bp.as_dict() == pytest.approx({**doubled, "lf": hc.lf, "lr": hc.lr})
    assert len(fc.corners()) == 16
