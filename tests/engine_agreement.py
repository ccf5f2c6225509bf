"""The engine-agreement matrix: one controller run by the Python loop and by the kernel.

Shared by ``tests/test_engine.py`` (the thesis's controllers) and
``tests/test_engine_benchmark_controllers.py`` (the benchmark's); each names its own factors
in a :class:`Matrix`. A plain module beside the tests: pytest's default ("prepend") import
mode puts ``tests/`` on ``sys.path``, as ``tests/test_notebooks_clean.py`` relies on for
``from conftest import ...``.

The bound: the kernel repeats the Python loop's arithmetic operation by operation (same libm
exp/sin/cos/pow, no fastmath), so the records are expected to be identical; |Δx| ≤ 1e-12 m is
the issue's bound (10⁻⁷ of one encoder count), with identical encoder counts (x_meas) and DAC
outputs (u), which a last-bit difference of x could flip only at an exact count edge.
"""

import itertools
from dataclasses import dataclass

import numpy as np

from frictionlib.params import LuGre
from frictionlib.simulation import COLUMNS, simulate


@dataclass(frozen=True)
class Matrix:
    """The factors of an agreement matrix, each a dict name → value.

    ``controllers``: name → factory (a fresh controller per run); ``sensings``: name →
    Sensing; ``references``: name → reference; ``mismatch``: name → (plant friction,
    controller's friction model, controller's cart), None = the simulation's.
    """

    controllers: dict
    sensings: dict
    references: dict
    mismatch: dict

    def make(self, name, model=None, model_cart=None):
        """A fresh controller ``name``, its friction model and cart replaced where given."""
        ctrl = self.controllers[name]()
        if model is not None and hasattr(ctrl, "friction"):
            ctrl.friction = model
        if model_cart is not None:
            ctrl.cart = model_cart
        return ctrl

    def cases(self):
        """Every controller × every sensing (references and mismatch rotate), then every
        reference × every mismatch (controllers rotate): each pair of factors meets once.

        Returns
        -------
        list of (controller, sensing, reference, mismatch) names
        """
        refs, mism, ctrls = list(self.references), list(self.mismatch), list(self.controllers)
        sens = list(self.sensings)
        cases = []
        for i, (c, s) in enumerate(itertools.product(ctrls, sens)):
            cases.append((c, s, refs[i % len(refs)], mism[i % len(mism)]))
        for i, (r, m) in enumerate(itertools.product(refs, mism)):
            cases.append((ctrls[i % len(ctrls)], sens[i % len(sens)], r, m))
        return cases

    def run(self, case, engine, duration=0.8, rate=2000.0):
        """``(SimulationResult, controller)`` of one case on ``engine``; duration [s], rate [Hz]."""
        c, s, r, m = case
        plant_friction, model, model_cart = self.mismatch[m]
        ctrl = self.make(c, model, model_cart)
        return simulate(ctrl, self.references[r], duration, rate, sensing=self.sensings[s],
                        plant_friction=plant_friction, engine=engine), ctrl


def assert_agree(py, co):
    """The records of two runs agree to the module's bound (see the module docstring)."""
    a, b = py.data, co.data
    assert list(a.columns) == list(b.columns) == list(COLUMNS)
    assert len(a) == len(b)
    dx = float(np.max(np.abs(a.x.to_numpy() - b.x.to_numpy())))
    assert dx <= 1e-12, dx
    # Identical encoder counts and DAC codes.
    np.testing.assert_array_equal(a.x_meas.to_numpy(), b.x_meas.to_numpy())
    np.testing.assert_array_equal(a.u.to_numpy(), b.u.to_numpy())
    # The rest to the same 1e-12 of its SI unit (z: of its natural scale Fs/σ0 ≈ 2e-5 m; F is
    # recomputed from z through σ0 + σ1 p, up to ~2.5e7 N/m, hence 1e-12 of that scale).
    for col, atol in (("v", 1e-12), ("z", 1e-12 * LuGre().z_max), ("u_cmd", 1e-12),
                      ("v_est", 1e-12), ("z_hat", 1e-12 * LuGre().z_max), ("F", 1e-9)):
        np.testing.assert_allclose(a[col], b[col], rtol=0, atol=atol, err_msg=col)


def assert_same_state(ctrl_py, ctrl_co, names):
    """The controller's state attributes ``names`` (those it has) are left alike by both."""
    for name in names:
        if hasattr(ctrl_py, name):
            assert getattr(ctrl_py, name) == getattr(ctrl_co, name), name
