"""Tests of frictionlib.errata: the register of misprints and the printed forms kept there.

Oracles: the thesis's printed formulas written out here (eq. 5.2, eq. 7.49 with ẍ_d,
the §6.4.1 denominator), and the corrected library objects they are contrasted with.
"""

import math

import numpy as np
import pytest

from frictionlib import LuGre, RefSample, Sensing, Sine, errata, friction, metrics, simulate
from frictionlib.controllers import PD, DynamicFeedback
from frictionlib.design import spr_re_g

S0, S1, M = 1e5, 495.0, 2.0


# -- the register ----------------------------------------------------------------------------------

def test_every_reference_resolves_to_a_library_object():
    assert sorted(errata.ERRATA) == [f"E{i}" for i in range(1, 10)]
    for e in errata.ERRATA.values():
        assert e.implemented_in, e.number
        for dotted in e.implemented_in + e.printed_in:
            assert errata.resolve(dotted) is not None, dotted


def test_the_printed_variants_are_registered_where_they_live():
    printed = {n: e.printed_in for n, e in errata.ERRATA.items()}
    assert printed["E1"] == ("errata.printed_steady_state_friction",)
    assert printed["E3"] == ("errata.PrintedFeedforward",)
    assert printed["E9"] == ("errata.re_g_printed",)
    assert "controllers.DynamicFeedback(observer_sign='printed')" in printed["E2"]
    assert "params.Sensing(filter_form='printed')" in printed["E4"]
    # Each printed function and class of this module is registered under some item.
    kept = {"printed_steady_state_friction", "PrintedFeedforward", "re_g_printed"}
    registered = {d.split(".", 1)[1] for p in printed.values() for d in p
                  if d.startswith("errata.")}
    assert kept == registered


def test_resolve_ignores_an_option_and_rejects_unknown_names():
    assert errata.resolve("params.Sensing(filter_form='printed')") is Sensing
    assert errata.resolve("controllers.DynamicFeedback.q") is DynamicFeedback.q
    with pytest.raises(AttributeError):
        errata.resolve("design.no_such_function")
    with pytest.raises(ModuleNotFoundError):
        errata.resolve("no_such_module.x")


def test_table_rows_with_and_without_the_printed_column():
    rows = errata.table()
    assert len(rows) == 9 and all(len(r) == 5 for r in rows)
    assert rows[0][0] == "E1" and "frictionlib.friction.steady_state_friction" in rows[0][4]
    with_printed = {r[0]: r for r in errata.table(printed=True)}
    assert all(len(r) == 6 for r in with_printed.values())
    assert with_printed["E9"][5] == "frictionlib.errata.re_g_printed"
    assert with_printed["E7"][5] == "—"                         # notation only: nothing kept


# -- E1: eq. (5.2) as printed ------------------------------------------------------------------

def test_printed_steady_state_friction_is_eq_5_2_as_printed():
    model = LuGre()
    v = np.array([-0.02, -1e-9, 1e-9, 0.005, 0.02])
    e = np.exp(-(v / model.vs) ** 2)
    expected = (model.Fc + (model.Fs + model.Fc) * e) * np.sign(v) + model.sigma2 * v
    # The same expression, rounding only.
    np.testing.assert_allclose(errata.printed_steady_state_friction(model, v), expected,
                               rtol=1e-14)
    # At v → 0⁺ it gives F_S + 2F_C = 6.15 N where the corrected form gives F_S = 2.15 N.
    assert errata.printed_steady_state_friction(model, 1e-12) == pytest.approx(6.15, abs=1e-9)
    assert friction.steady_state_friction(model, 1e-12) == pytest.approx(2.15, abs=1e-9)


# -- E3: the feed-forward ẍ_d of (7.49) as printed --------------------------------------------

def test_printed_feedforward_passes_the_acceleration_divided_by_m():
    inner = DynamicFeedback.from_poles(-10 + 10j)
    printed = errata.PrintedFeedforward(DynamicFeedback.from_poles(-10 + 10j))
    for c in (inner, printed):
        c.bind_model(LuGre(), None)
        c.reset(2e-4)
    ref = RefSample(0.01, 0.02, 3.0)
    u_corrected = inner.update(0.0, 0.0, 0.0, ref)
    u_printed = printed.update(0.0, 0.0, 0.0, ref)
    # K u differs by (m − 1) ẍ_d: m ẍ_d = 6 N in the corrected law, ẍ_d = 3 N as printed.
    assert (u_corrected - u_printed) * 0.667 == pytest.approx((M - 1.0) * 3.0, rel=1e-12)
    assert printed.z_hat == inner.z_hat == 0.0                 # the wrapped observer's ẑ
    with pytest.raises(ValueError, match="not a DynamicFeedback"):
        errata.PrintedFeedforward(PD(1.0, 1.0))


def test_printed_feedforward_leaves_a_tracking_error_of_a_quarter_mm():
    def max_error(ctrl):
        run = simulate(ctrl, Sine(0.1, 1.0), 2 * math.pi, 5000.0, sensing=Sensing.ideal())
        return metrics.tracking_error(run, start=2.0)["max"]

    corrected = max_error(DynamicFeedback.from_poles(-10 + 10j))
    printed = max_error(errata.PrintedFeedforward(DynamicFeedback.from_poles(-10 + 10j)))
    # ERRATA E3: ≈ 0.01 mm with m ẍ_d, ≈ 0.26 mm with ẍ_d (measured 0.0093 and 0.259 mm);
    # bands of a factor 2 and 20 % around those values.
    assert corrected < 2e-5
    assert 2.0e-4 < printed < 3.2e-4


# -- E9: the §6.4.1 denominator as printed -----------------------------------------------------

def test_re_g_printed_has_the_printed_denominator_and_the_same_sign():
    w = np.logspace(-3, 6, 400)
    for k1, k2 in ((350.0, 450.0), (350.0, 300.0), (3e4, 450.0)):
        a = k1 - M * w * w
        expected = (S0 * a + S1 * k2 * w * w) / (a * a + k2 * w * w)
        # The same expression, rounding only (relative to the largest value near resonance).
        np.testing.assert_allclose(errata.re_g_printed(w, k1, k2), expected, rtol=1e-12)
        # Harmless: both denominators are positive, so the sign of Re G is the same.
        assert np.array_equal(np.sign(errata.re_g_printed(w, k1, k2)),
                              np.sign(spr_re_g(w, k1, k2)))
    # …but the values differ wherever k2 ≠ 1 and ω > 0.
    assert not np.allclose(errata.re_g_printed(w, 350.0, 450.0), spr_re_g(w, 350.0, 450.0))
