"""Plausible parameter ranges: coverage of every field, the named sets inside them,
values just outside rejected with a message naming field, value, range and unit."""

import math
import re
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from suspension_env.physics import (
    PARAMETER_SETS,
    DCMotorParams,
    FullCarParams,
    HalfCarParams,
    IdealForceParams,
    MRDamper,
    MRDamperParams,
    ParameterSet,
    QuarterCarParams,
    SharpParams,
    UncertainParameter,
    UncertaintySet,
    check_plausible,
    get_parameter_set,
)
from suspension_env.physics.plausibility import PLAUSIBLE_RANGES

CLASSES = (QuarterCarParams, HalfCarParams, FullCarParams, MRDamperParams, DCMotorParams,
           SharpParams, IdealForceParams)
FIELDS = {f.name for cls in CLASSES for f in fields(cls)}


def test_every_parameter_field_has_exactly_one_range():
    assert set(PLAUSIBLE_RANGES) == FIELDS  # nothing missing, no entry for a non-field
    for name, r in PLAUSIBLE_RANGES.items():
        assert 0.0 <= r.low < r.high < math.inf, name
        assert r.reason, name


@pytest.mark.parametrize("name", sorted(PARAMETER_SETS))
def test_named_sets_nominal_values_and_uncertainty_boxes_are_plausible(name):
    pset = PARAMETER_SETS[name]
    check_plausible(pset.values(), name)
    for corner in pset.corners():  # the box is a product: its corners span every bound
        check_plausible(corner, name)
    for p in pset.uncertainty.parameters:
        r = PLAUSIBLE_RANGES[p.name]
        assert r.low <= p.low and p.high <= r.high, (name, p.name)
    pset.check_plausible()  # nominal values and every bound, through the set


def test_seed001_passive_reference_car_is_plausible():
    check_plausible(get_parameter_set("seed001_quarter_motor").extras["passive_plant"]
                    .as_dict())


@pytest.mark.parametrize("name", sorted(PLAUSIBLE_RANGES))
def test_just_outside_a_range_raises_naming_field_value_range_and_unit(name):
    r = PLAUSIBLE_RANGES[name]
    check_plausible({name: r.low})  # closed range: the bounds themselves pass
    check_plausible({name: r.high})
    unit = f" {r.unit}" if r.unit else ""
    for bad in (np.nextafter(r.low, -np.inf), np.nextafter(r.high, np.inf)):
        with pytest.raises(ValueError) as err:
            check_plausible({name: float(bad)}, "owner")
        msg = str(err.value)
        shown = re.match(rf"owner: {name} = (\S+){re.escape(unit)} is outside the "
                         r"plausible range \[", msg)
        assert shown and float(shown.group(1)) == bad, msg  # the exact value is shown
        assert f"]{unit} of {r.reason}" in msg
        lo, hi = re.search(r"range \[([^,]+), ([^\]]+)\]", msg).groups()
        assert (float(lo), float(hi)) == (r.low, r.high)


def test_message_example():
    with pytest.raises(ValueError) as err:
        check_plausible({"M": 1e-6}, "seed000_halfcar_mr")
    assert str(err.value) == ("seed000_halfcar_mr: M = 1e-06 kg is outside the plausible "
                              "range [100, 10000] kg of a body mass (a light quadricycle "
                              "to a medium truck)")
    with pytest.raises(ValueError, match=r"delta = 10 is outside the plausible range "
                                         r"\[0\.05, 5\] of"):
        check_plausible({"delta": 10})


def test_unknown_names_and_non_numbers_rejected():
    with pytest.raises(ValueError, match=r"unknown parameter name\(s\) \['mass'\]"):
        check_plausible({"mass": 800.0})
    with pytest.raises(ValueError, match=r"parameters\.M must be a real number, got '800'"):
        check_plausible({"M": "800"})
    with pytest.raises(ValueError, match=r"parameters\.M must be a finite real number"):
        check_plausible({"M": float("nan")})
    check_plausible({"M": np.float32(800.0), "lf": np.int64(1)})


def test_parameter_set_check_plausible():
    pset = get_parameter_set("seed000_halfcar_mr")
    pset.check_plausible({"M": 600.0, "tau": 0.018})
    with pytest.raises(ValueError, match=r"^seed000_halfcar_mr: M = 60000 kg is outside"):
        pset.check_plausible({"M": 60000.0})  # a mass in the wrong unit
    with pytest.raises(ValueError, match=r"^seed000_halfcar_mr: tau = 2 s is outside"):
        pset.check_plausible({"tau": 2.0})
    # names that are fields elsewhere but not of this set: rejected as params() does
    for bad in ({"ms": 300.0}, {"Phi": 40.0}):
        with pytest.raises(ValueError) as a:
            pset.check_plausible(bad)
        with pytest.raises(ValueError) as b:
            pset.params(bad)
        assert str(a.value) == str(b.value)
        assert "unknown parameter name" in str(a.value)
    with pytest.raises(ValueError, match=r"seed000_halfcar_mr\.I must be a real number"):
        pset.check_plausible({"I": "1100"})


def test_parameter_set_check_plausible_covers_the_uncertainty_box():
    base = get_parameter_set("seed000_halfcar_mr")
    wide = ParameterSet(name="wide", description="box reaching an implausible mass",
                        plant=base.plant, actuator=MRDamper(),
                        actuator_params=base.actuator_params,
                        uncertainty=UncertaintySet((UncertainParameter("M", 800.0, 50.0,
                                                                       800.0),)))
    wide.check_plausible({"M": 800.0})
    with pytest.raises(ValueError, match=r"wide \(uncertainty low bound\): M = 50 kg"):
        wide.check_plausible()


def test_ranges_are_not_enforced_by_the_dataclasses():
    # the physics layer may study extreme values: only meaningless ones are rejected
    hc = HalfCarParams(**dict(get_parameter_set("seed000_halfcar_mr").plant.as_dict(),
                              M=1e-6))
    assert hc.M == 1e-6
    with pytest.raises(ValueError):
        check_plausible({"M": hc.M})


def test_docs_table_is_the_code_table():
    text = (Path(__file__).parents[1] / "docs" / "physics.md").read_text()
    rows = re.findall(r"^\| `(\w+)` \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \|", text,
                      flags=re.M)
    doc = {n: (float(lo), float(hi), "" if u.strip() == "-" else u.strip(), why.strip())
           for n, lo, hi, u, why in rows if n in PLAUSIBLE_RANGES}
    assert doc == {n: tuple(r) for n, r in PLAUSIBLE_RANGES.items()}
