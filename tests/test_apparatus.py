"""frictionlib.apparatus: the apparatus's numbers (§3.1.2) and the pulley radius they imply.

Oracle: the DC-motor relations K = k/(R r), back-EMF damping k²/(R r²), worked by hand
from 1 275 rpm at 24 V and 10 Ω (ERRATA "Not given").
"""

import math

import pytest

from frictionlib import Cart, LuGre, Sensing
from frictionlib import apparatus as ap


def test_motor_numbers_of_section_3_1_2():
    assert (ap.NO_LOAD_SPEED_RPM, ap.MOTOR_RESISTANCE) == (1275.0, 10.0)


def test_pulley_radius_estimates_agree_with_the_library_radius():
    est = ap.pulley_radius_estimates()
    omega = 1275 * 2 * math.pi / 60                              # 133.5 rad/s
    k = 24.0 / omega                                              # 0.180 V·s/rad
    assert est["omega_no_load"] == pytest.approx(omega, rel=1e-14)
    assert est["k_motor"] == pytest.approx(k, rel=1e-14)
    # (i) r = k/(R K) ≈ 27 mm.
    assert est["r_no_load"] == pytest.approx(k / (10.0 * 0.667), rel=1e-14)
    # (ii) k²/(R r²) = K² R = 4.45 N·s/m, almost all of σ2 = 4.6.
    assert est["back_emf_damping"] == pytest.approx(0.667 ** 2 * 10.0, rel=1e-14)
    assert est["back_emf_damping"] < est["sigma2"] == 4.6
    # (iii) r ≥ (24 K − F_C)/(σ2 ω_nl) ≈ 22.8 mm.
    assert est["r_min"] == pytest.approx((24 * 0.667 - 2.0) / 4.6 / omega, rel=1e-14)
    # The library's r = 26 mm lies between (iii) and (i), 2.6 % below (i).
    assert est["r_min"] < est["r_used"] == 0.026 < est["r_no_load"]
    assert est["resolution"] == Sensing().resolution and est["counts_per_rev"] == 3600


def test_pulley_radius_estimates_follow_their_inputs():
    other = ap.pulley_radius_estimates(cart=Cart(K=1.0), friction=LuGre(sigma2=3.0),
                                       sensing=Sensing(pulley_radius=0.02), no_load_rpm=1000.0,
                                       resistance=5.0)
    omega = 1000 * 2 * math.pi / 60
    assert other["r_no_load"] == pytest.approx(24.0 / omega / 5.0, rel=1e-14)
    assert other["back_emf_damping"] == pytest.approx(5.0, rel=1e-14)
    assert other["r_used"] == 0.02
    for bad in (dict(no_load_rpm=0.0), dict(resistance=-1.0), dict(no_load_rpm=math.inf)):
        with pytest.raises(ValueError):
            ap.pulley_radius_estimates(**bad)
