"""Exercises of notebook 05b_your_own_data (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

import numpy as np

from .. import identification as idf
from ..params import LuGre, Sensing
from ..studies import own_data
from . import Exercise, Mistake

# 05b.2: a record whose positions have a standard deviation of 40 mm, simulated with an
# RMS error of 2 mm that has zero mean (nothing a constant offset could remove).
_STD_Y, _RMS_E = 0.040, 0.003  # 05b.2 [m] (with 2 mm the index is 95, the intervals' %)

# 05b.3: the EMPS drive's gains and force constant as the data set gives them (rounded), and
# the Coulomb friction of the IDIM-LS fit (rounded).
_KP, _KV, _GTAU, _FC = 160.18, 243.45, 35.15, 20.4


def _fit_index():
    k = np.arange(1000)
    y = _STD_Y * np.sqrt(2.0) * np.sin(2 * np.pi * k / 1000)
    e = _RMS_E * np.sqrt(2.0) * np.cos(2 * np.pi * k / 1000)
    return idf.fit_metrics(y, y + e)


def _presliding_counts(level):
    return level / LuGre().sigma0 / Sensing().resolution


EXERCISES = (
    Exercise(
        "05b.1",
        "The thesis's model (§5.4) has F_S = 2.15 N and σ0 = 10⁵ N/m; the lab cart's encoder has "
        "3 600 counts per revolution on a 0.026 m pulley. How many encoder counts is the whole "
        "presliding range F_S/σ0 (Property 1)? Answer as a number of counts (dimensionless).",
        "counts", lambda: _presliding_counts(LuGre().Fs),
        mistakes=(
            Mistake(lambda: _presliding_counts(LuGre().Fc),
                    "that uses F_C; the bristle deflection is bounded by F_S/σ0 (Property 1)."),
            Mistake(lambda: LuGre().Fs / LuGre().sigma0 / (0.026 / 3600),
                    "one count is the arc 2π r/3600 of the pulley, not r/3600."),
            Mistake(lambda: 1.0 / _presliding_counts(LuGre().Fs),
                    "upside down: counts per presliding range, not presliding range in counts."),
        ),
        rtol=0.01, hint="LuGre().z_max and Sensing().resolution give both lengths in metres."),
    Exercise(
        "05b.2",
        "A model simulated on a record gives positions whose error has an RMS of 3 mm and zero "
        "mean; the measured positions have a standard deviation of 40 mm. What is the fit "
        "index 100 (1 − ‖e‖/‖y − ȳ‖) (identification.fit_metrics)? Answer in %.",
        "%", lambda: _fit_index().fit,
        mistakes=(
            Mistake(lambda: _fit_index().nrmse,
                    "that is the NRMSE (error relative to the spread), not the fit index, which "
                    "is 100 % for a perfect model."),
            Mistake(lambda: 100 * (1 - (_RMS_E / _STD_Y) ** 2),
                    "that squares the ratio (a coefficient of determination); the fit index "
                    "compares norms, not squared norms."),
        ),
        rtol=0.001),
    Exercise(
        "05b.3",
        "The EMPS drive's cascade is vir = kv (kp (qg − q) − v̂) with kp = 160.18 1/s and "
        "kv = 243.45 V/(m/s), and the force is gtau·vir with gtau = 35.15 N/V. At standstill "
        "(v̂ = 0), how far must q lag behind qg before the drive force reaches the Coulomb "
        "friction F_C = 20.4 N? Answer in µm.",
        "µm", lambda: 1e6 * _FC / own_data.cascade_stiffness(_KP, _KV, _GTAU),
        mistakes=(
            Mistake(lambda: 1e6 * _FC / (_KP * _KV),
                    "that leaves out gtau: vir is a voltage, the force is gtau·vir."),
            Mistake(lambda: 1e6 * _FC / (_GTAU * _KP),
                    "that leaves out the velocity-loop gain kv, which multiplies the whole "
                    "bracket."),
            Mistake(lambda: _FC / own_data.cascade_stiffness(_KP, _KV, _GTAU) / 5e-8,
                    "that is the lag in encoder counts of 0.05 µm; the question asks µm."),
        ),
        rtol=0.005, hint="studies.own_data.cascade_stiffness(kp, kv, gtau) is the force per "
                         "metre of lag."),
)
