import numpy as np
import pytest

from suspension_env.physics import (
    FullCarParams,
    HalfCarParams,
    QuarterCarParams,
)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def asym_full_car():
    """A full car with unequal front/rear geometry, tire damping and anti-roll bars."""
    return FullCarParams(M=1400.0, I_pitch=2100.0, I_roll=520.0, lf=1.1, lr=1.6, tf=0.78,
                         tr=0.74, mu_f=42.0, mu_r=38.0, k_f=28000.0, k_r=22000.0, c_f=2500.0,
                         c_r=2100.0, kt_f=230000.0, kt_r=210000.0, ct_f=150.0, ct_r=120.0,
                         k_arb_f=18000.0, k_arb_r=9000.0)


QC = QuarterCarParams(ms=300.0, mu=40.0, ks=20000.0, cs=1500.0, kt=180000.0)
HC = HalfCarParams(M=900.0, I=1400.0, lf=1.2, lr=1.5, mu_f=45.0, mu_r=40.0, k_f=25000.0,
                   k_r=21000.0, c_f=1800.0, c_r=1600.0, kt_f=220000.0, kt_r=200000.0)
