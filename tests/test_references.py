"""Tests of frictionlib.references: values, derivatives and the jumps of the composite path."""

import math

import numpy as np
import pytest

from frictionlib.references import (
    Composite,
    Hold,
    Ramp,
    RefSample,
    Sine,
    Step,
    thesis_composite_path,
)

# Central differences with h = 1e-5 s: truncation h²/6·|x'''| ≤ 1e-10·ω³A, rounding
# eps·|x|/h ≈ 1e-11; 1e-7 absolute bounds both for the amplitudes and frequencies used here.
H = 1e-5
FD_TOL = 1e-7


def _central(ref, t):
    xp, vp, _ = ref.evaluate(t + H)
    xm, vm, _ = ref.evaluate(t - H)
    return (xp - xm) / (2 * H), (vp - vm) / (2 * H)


SMOOTH = [Hold(0.05), Ramp(rate=0.01, start=0.02), Sine(0.1, 1.0), Sine(0.05, 3.0, phase=0.4,
                                                                       offset=0.01),
          Step(0.1, t0=1.0)]


@pytest.mark.parametrize("ref", SMOOTH, ids=lambda r: type(r).__name__)
def test_derivatives_match_finite_differences(ref):
    t = np.linspace(0.013, 6.0, 400)
    t = t[np.abs(t - 1.0) > 2 * H]           # away from the step's jump
    _, v, a = ref.evaluate(t)
    dx, dv = _central(ref, t)
    np.testing.assert_allclose(v, dx, atol=FD_TOL)
    np.testing.assert_allclose(a, dv, atol=FD_TOL)


def test_composite_derivatives_match_finite_differences_between_jumps():
    ref = thesis_composite_path()
    t = np.linspace(0.0, 14.0, 2001)
    t = t[(np.abs(t - 4.0) > 1e-3) & (np.abs(t - 8.0) > 1e-3) & (t > 1e-3)]
    _, v, a = ref.evaluate(t)
    dx, dv = _central(ref, t)
    np.testing.assert_allclose(v, dx, atol=FD_TOL)
    np.testing.assert_allclose(a, dv, atol=FD_TOL)


def test_values():
    x, v, a = Sine(0.1, 1.0).evaluate(np.array([0.0, math.pi / 2]))
    np.testing.assert_allclose(x, [0.0, 0.1], atol=1e-16)
    np.testing.assert_allclose(v, [0.1, 0.0], atol=1e-16)
    np.testing.assert_allclose(a, [0.0, -0.1], atol=1e-16)
    x, v, a = Step(0.1, t0=0.5, initial=0.02).evaluate(np.array([0.0, 0.4999, 0.5, 3.0]))
    np.testing.assert_allclose(x, [0.02, 0.02, 0.12, 0.12], rtol=1e-15)   # 0.02 + 0.1 rounds
    np.testing.assert_array_equal(v, 0.0)
    np.testing.assert_array_equal(a, 0.0)
    x, v, a = Ramp(0.01, 0.02).evaluate(np.array([0.0, 2.0]))
    np.testing.assert_allclose(x, [0.02, 0.04])
    np.testing.assert_array_equal(v, 0.01)
    x, _, _ = Hold(0.05).evaluate(np.zeros(3))
    np.testing.assert_array_equal(x, 0.05)


def test_step_at_zero_is_a_regulator_task():
    x, _, _ = Step(0.1).evaluate(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(x, [0.1, 0.1])


def test_composite_path_jumps():
    ref = thesis_composite_path()
    eps = 1e-9
    t = np.array([4.0 - eps, 4.0, 8.0 - eps, 8.0])
    x, v, a = ref.evaluate(t)
    # Hold 5 cm → ramp from 2 cm: a 3 cm jump down; the ramp ends at 2 + 4 = 6 cm and the sine
    # starts at 0: a 6 cm jump down. The derivatives are those of the pieces (no impulses).
    assert x[0] == pytest.approx(0.05) and x[1] == pytest.approx(0.02)
    assert x[2] == pytest.approx(0.06, abs=1e-10) and x[3] == pytest.approx(0.0, abs=1e-15)
    assert v[0] == 0.0 and v[1] == 0.01 and v[2] == 0.01 and v[3] == pytest.approx(0.05)
    np.testing.assert_array_equal(a[:3], 0.0)
    # Each piece runs in its own time: the sine at 8 + π/2 s is at its crest.
    assert ref.evaluate(np.array([8.0 + math.pi / 2]))[0][0] == pytest.approx(0.05)
    # Steps of the record: exactly two jumps larger than a sample's motion on a 1 kHz grid.
    tt = np.arange(0, 14.0, 1e-3)
    jumps = np.flatnonzero(np.abs(np.diff(ref.evaluate(tt)[0])) > 1e-3)
    np.testing.assert_allclose(tt[jumps + 1], [4.0, 8.0], atol=1e-9)


def test_composite_generic():
    ref = Composite(((0.0, Step(0.1)), (1.0, Sine(0.02, 2.0)), (2.5, Hold(-0.01))))
    x, v, _ = ref.evaluate(np.array([0.5, 1.0, 2.0, 2.5, 10.0]))
    np.testing.assert_allclose(x, [0.1, 0.0, 0.02 * math.sin(2.0), -0.01, -0.01])
    np.testing.assert_allclose(v[1], 0.04)


@pytest.mark.parametrize("segments", [
    (),
    ((0.5, Hold(0.0)),),                           # must begin at 0
    ((0.0, Hold(0.0)), (2.0, Hold(1.0)), (1.0, Hold(0.0))),   # must increase
    ((0.0, Hold(0.0)), (1.0, Hold(1.0)), (1.0, Hold(0.0))),
    ((0.0, "not a reference"),),
    ((0.0, Hold(0.0)), (math.nan, Hold(1.0))),
])
def test_composite_validation(segments):
    with pytest.raises(ValueError, match="Composite"):
        Composite(segments)


@pytest.mark.parametrize("make,field", [
    (lambda: Sine(omega=0.0), "omega"), (lambda: Sine(omega=-1.0), "omega"),
    (lambda: Sine(amplitude=math.nan), "amplitude"), (lambda: Step(t0=-1.0), "t0"),
    (lambda: Step(amplitude="0.1"), "amplitude"), (lambda: Ramp(rate=math.inf), "rate"),
    (lambda: Hold(math.nan), "value"),
])
def test_reference_validation(make, field):
    with pytest.raises(ValueError, match=field):
        make()


def test_refsample_fields():
    r = RefSample(0.1, 0.2, 0.3)
    assert (r.x, r.v, r.a) == (0.1, 0.2, 0.3)


def test_evaluate_returns_arrays_of_the_input_shape():
    for ref in SMOOTH + [thesis_composite_path()]:
        t = np.linspace(0, 3, 12).reshape(3, 4)
        out = ref.evaluate(t)
        assert len(out) == 3 and all(np.shape(o) == (3, 4) for o in out)
