"""Experiments of notebook 08: conclusions and future work (thesis ch. 8).

Every function runs the library (:func:`frictionlib.simulate`,
:func:`frictionlib.simulate_batch`, the controllers, :mod:`frictionlib.metrics`,
:mod:`frictionlib.identification`, :mod:`frictionlib.thesis`) and returns plain
data (DataFrames, dataclasses) for the notebook to print and plot. SI units
throughout (m, s, V, N, Hz); poles are ``−b1 + b2 i`` [1/s]; error convention
e = x − x_d (so for a positive step a negative steady-state error means short
of the target).

The three controllers as the thesis runs them on the apparatus
(:data:`CONTROLLERS`):

- PD with poles −10±10i (eq. 6.2) at 250 Hz, raw velocity every cycle (§6.3);
- C-O-A-L, k1 = 350, k2 = 450, k = 0.001 (eqs. 6.4–6.6) at 3 kHz, velocity every
  10 cycles filtered with a = 80 1/s (§6.4.3; corrected filter, ERRATA E4);
- the new dynamic feedback with poles −10±10i (eq. 7.49, ERRATA E2, E3) at
  5 kHz, velocity every 25 cycles filtered with a = 60 1/s (§7.4.3).

Sections: the reproduction table on a subset of rows (:func:`reproduction_subset`),
model mismatch (:func:`mismatch_sweep`), and the future work of §8.2 —
direction-dependent friction (:func:`directional_experiment`), the observer's
integrator versus the sample rate (:func:`integrator_vs_rate`) and velocity
estimation alternatives (:func:`velocity_variants`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .. import datasets as ds
from .. import friction as fr
from .. import identification as idf
from .. import labdata, metrics
from .. import thesis as th
from ..controllers import VELOCITY_CUTOFF
from ..params import DirectionalLuGre, LuGre, Sensing, validate_number
from ..references import Sine, Step
from ..registry import ControllerSetup
from ..simulation import SimulationError, simulate, simulate_batch

if TYPE_CHECKING:
    from ..friction import FrictionModel
    from ..simulation import SimulationResult

__all__ = ["CONTROLLERS", "MISMATCH_SCALES", "NB08_IDS", "HARDWARE_1CM_PCT",
           "reproduction_subset", "disagreements", "MismatchSweep", "mismatch_sweep",
           "mismatch_metrics",
           "mismatch_run", "matching_scales", "asymmetric_plant",
           "glide_models", "directional_experiment", "cutoff_p_dt", "integrator_vs_rate",
           "integrator_pair", "VELOCITY_VARIANTS", "velocity_variants", "directional_summary",
           "integrator_summary", "lowest_rate", "velocity_summary"]


# --------------------------------------------------------------------------------------
# The three controllers on the apparatus
# --------------------------------------------------------------------------------------

#: The controllers of the mismatch sweep, keyed by kind (the thesis's names are aliases); the
#: rate, velocity estimate and filter are the thesis's for the kind (thesis.APPARATUS).
CONTROLLERS: dict[str, ControllerSetup] = {
    "PD": ControllerSetup("PD", "PD, poles −10±10i, 250 Hz", dict(pole=-10 + 10j)),
    "COAL": ControllerSetup("COAL", "C-O-A-L, k1 = 350, k2 = 450, 3 kHz"),
    "DF": ControllerSetup("DF", "new controller, poles −10±10i, 5 kHz", dict(pole=-10 + 10j)),
}

#: Plant friction relative to the controller's model (``LuGre().scaled(s)``).
MISMATCH_SCALES: tuple[float, ...] = (0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2)

#: Hardware steady-state error of the new controller at 1 cm, fig. 7.3 ("almost 10 %") [%].
HARDWARE_1CM_PCT: float = 10.0

#: Rows of the reproduction table run in notebook 08 (the step experiments of figs.
#: 6.16, 7.2–7.4 and 7.9 whose verdicts cover every kind of finding; the compared rows
#: are added by :func:`frictionlib.thesis.reproduce`).
NB08_IDS: tuple[str, ...] = ("coal_10cm", "pd_10_10cm", "df_10_1cm", "pd_10_1cm", "df_4_1cm",
                             "df_vs_coal_hunt")


def _setup(name):
    """The setup of a controller name or alias (:func:`frictionlib.thesis.controller_kind`)."""
    key = th.controller_kind(name)
    if key not in CONTROLLERS:
        raise ValueError(f"mismatch_sweep: controller {name!r} ({key}) is not one of the "
                         f"thesis's experiments; expected one of {', '.join(CONTROLLERS)}")
    return CONTROLLERS[key]


def _check_phases(owner, phases):
    phases = tuple(phases)
    if not phases:
        raise ValueError(f"{owner}: phases is empty")
    for ph in phases:
        validate_number(owner, "phase", ph, low=0, high=1, high_open=True,
                        allowed="encoder phase must lie in [0, 1)")
    return phases


def _check_duration(owner, duration):
    return validate_number(owner, "duration", duration, low=0, low_open=True,
                           allowed="duration must be > 0 s")


# --------------------------------------------------------------------------------------
# The reproduction table
# --------------------------------------------------------------------------------------

def reproduction_subset(ids: Sequence[str] = NB08_IDS, phases: Sequence[float] = th.QUICK_PHASES,
                        progress: Callable[[int, int, str], object] | None = None) -> pd.DataFrame:
    """The thesis-versus-simulation table of :func:`frictionlib.thesis.reproduce` for some rows.

    With the model-mismatch probe (plant friction ×0.8 and ×1.2) on rows that
    differ, unlike ``reproduce(quick=True)``. The full table (all rows, five
    encoder phases): ``python -m frictionlib reproduce`` (about a minute).

    Parameters
    ----------
    ids : sequence of str
        Experiment ids (``frictionlib/data/thesis_experiments.csv``); the rows they
        compare with are run too.
    phases : sequence of float
        Encoder phases of the quantised runs.
    progress : callable, optional
        ``progress(i, n, id)`` before each row.

    Returns
    -------
    pandas.DataFrame
        Columns figure, id, claim, thesis, ideal, quantised, verdict, why.
    """
    return th.reproduce(quick=False, phases=_check_phases("reproduction_subset", phases),
                        progress=progress, ids=ids)


def disagreements(table: pd.DataFrame) -> pd.DataFrame:
    """The rows of a reproduction table whose verdict is "differs" or "fails"."""
    if "verdict" not in getattr(table, "columns", ()):
        raise ValueError("disagreements: expected a table from reproduce()")
    return table[table["verdict"].isin(["differs", "fails"])]


# --------------------------------------------------------------------------------------
# Model mismatch
# --------------------------------------------------------------------------------------

@dataclass
class MismatchSweep:
    """Result of :func:`mismatch_sweep`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per (controller, scale, phase): ``ss_error_pct`` (signed, % of the
        step, mean over the last second), ``ss_error_m`` [m], ``reversals`` (error
        sign changes after arrival, :func:`metrics.hunting`), ``limit_cycle_m``
        (half peak-to-peak error over the late record [m]), ``arrived`` (covered
        half the step), ``du_rms_V`` (voltage noise [V]).
    interrupted : bool
        True if the sweep was stopped (KeyboardInterrupt) before the end; ``table``
        then holds the groups that finished.
    completed : list of str
        Controllers whose runs are in ``table``.
    elapsed : float
        Wall time [s].
    settings : dict
        step [m], duration [s], scales, phases, method.
    """

    table: pd.DataFrame
    interrupted: bool = False
    completed: list = field(default_factory=list)
    elapsed: float = 0.0
    settings: dict = field(default_factory=dict)

    def summary(self) -> pd.DataFrame:
        """Per (controller, scale): median, min and max over phases of the signed error [%],
        the median reversals and limit-cycle amplitude [m]."""
        if self.table.empty:
            return pd.DataFrame(columns=["controller", "scale", "ss_error_pct",
                                         "ss_error_min", "ss_error_max", "reversals",
                                         "limit_cycle_m"])
        g = self.table.groupby(["controller", "scale"], sort=False)
        out = g.agg(ss_error_pct=("ss_error_pct", "median"),
                    ss_error_min=("ss_error_pct", "min"), ss_error_max=("ss_error_pct", "max"),
                    reversals=("reversals", "median"), limit_cycle_m=("limit_cycle_m", "median"))
        return out.reset_index()


def mismatch_metrics(result: SimulationResult) -> dict[str, float]:
    """What the mismatch study measures on one run: steady-state error (% of the step and m),
    error reversals and limit-cycle amplitude [m] after arrival, RMS Δu [V]."""
    sse = metrics.steady_state_error(result)
    hunt = metrics.hunting(result)
    return dict(ss_error_pct=sse["percent"], ss_error_m=sse["error"],
                reversals=hunt["reversals"], limit_cycle_m=hunt["amplitude"],
                arrived=hunt["arrived"], du_rms_V=metrics.voltage_noise(result))


def _mismatch_rows(name, scales, phases, results):
    return [dict(controller=name, scale=scale, phase=phase, **mismatch_metrics(r))
            for (scale, phase), r in zip([(s, p) for s in scales for p in phases], results)]


def mismatch_sweep(scales: Sequence[float] = MISMATCH_SCALES,
                   controllers: Sequence[str] = tuple(CONTROLLERS), step: float = 0.01,
                   duration: float = 3.0, phases: Sequence[float] = (0.5,), method: str = "batch",
                   progress: Callable[[int, int, str], object] | None = None) -> MismatchSweep:
    """Steady-state error and hunting of each controller as the plant's friction is scaled.

    The controllers keep the thesis's model ``LuGre()`` (§5.4); the plant's
    friction is ``LuGre().scaled(s)`` (all friction forces × s, see
    :meth:`LuGre.scaled`). s < 1 means the model over-estimates the friction
    (over-compensation), s > 1 under-estimates it. Quantised sensing, each
    controller at its own rate and velocity estimate (:data:`CONTROLLERS`).

    Parameters
    ----------
    scales : sequence of float
        Plant friction / model friction, each > 0.
    controllers : sequence of str
        Keys of :data:`CONTROLLERS`.
    step : float
        Step size [m], nonzero.
    duration : float
        Length of each run [s]; the steady-state error is the mean over its last second.
    phases : sequence of float
        Encoder phases in [0, 1).
    method : {"batch", "single"}
        ``"batch"``: one :func:`frictionlib.simulate_batch` per controller over all
        scales × phases (a list of plant frictions); ``"single"``: one
        :func:`frictionlib.simulate` per scenario. Same records (the batch equals the
        single runs, ``tests/test_simulate.py``); the batch has a large per-sample
        overhead, so for a few scenarios the single runs can be faster.
    progress : callable, optional
        ``progress(i, n, label)`` before group i of n (one group per controller) and
        ``progress(n, n, "done")`` at the end.

    Returns
    -------
    MismatchSweep
        If interrupted (KeyboardInterrupt, e.g. the notebook's stop button), the
        groups finished so far with ``interrupted=True``.
    """
    owner = "mismatch_sweep"
    scales = tuple(validate_number(owner, "scale", s, low=0, low_open=True,
                                   allowed="friction scale must be > 0") for s in scales)
    if not scales:
        raise ValueError(f"{owner}: scales is empty")
    setups = [_setup(c) for c in controllers]
    if not setups:
        raise ValueError(f"{owner}: controllers is empty")
    step = validate_number(owner, "step", step, allowed="step in m")
    if step == 0:
        raise ValueError(f"{owner}: step = 0 m has no steady-state error in %")
    duration = _check_duration(owner, duration)
    if duration <= 1.0:
        raise ValueError(f"{owner}: duration = {duration} s must exceed the 1 s "
                         "steady-state window")
    phases = _check_phases(owner, phases)
    if method not in ("batch", "single"):
        raise ValueError(f"{owner}: method = {method!r}: expected 'batch' or 'single'")
    start = time.perf_counter()
    rows, completed, interrupted = [], [], False
    model = LuGre()
    scenarios = [(s, p) for s in scales for p in phases]
    try:
        for i, setup in enumerate(setups):
            if progress:
                progress(i, len(setups), setup.label)
            plants = [model.scaled(s) for s, _ in scenarios]
            sensings = [setup.sensing(p) for _, p in scenarios]
            if method == "batch":
                results = simulate_batch([setup.make(None) for _ in scenarios], Step(step),
                                         duration, setup.sample_rate, sensing=sensings,
                                         friction=model, plant_friction=plants)
            else:
                results = [simulate(setup.make(None), Step(step), duration, setup.sample_rate,
                                    sensing=sens, friction=model, plant_friction=plant)
                           for plant, sens in zip(plants, sensings)]
            rows.extend(_mismatch_rows(setup.name, scales, phases, results))
            completed.append(setup.name)
    except KeyboardInterrupt:
        interrupted = True
    if progress and not interrupted:
        progress(len(setups), len(setups), "done")
    table = pd.DataFrame(rows, columns=["controller", "scale", "phase", "ss_error_pct",
                                        "ss_error_m", "reversals", "limit_cycle_m", "arrived",
                                        "du_rms_V"])
    return MismatchSweep(table, interrupted, completed, time.perf_counter() - start,
                         dict(step=step, duration=duration, scales=scales, phases=phases,
                              method=method))


def mismatch_run(controller: str = "DF", scale: float = 1.0, step: float = 0.01,
                 duration: float = 3.0, phase: float = 0.5) -> SimulationResult:
    """One run of the sweep: ``controller`` on a ``step`` [m] with plant friction × ``scale``.

    ``controller`` is a key of :data:`CONTROLLERS` or an alias ("C-O-A-L", "new", …).
    """
    setup = _setup(controller)
    scale = validate_number("mismatch_run", "scale", scale, low=0, low_open=True,
                            allowed="friction scale must be > 0")
    return simulate(setup.make(None), Step(step), _check_duration("mismatch_run", duration),
                    setup.sample_rate, sensing=setup.sensing(phase), friction=LuGre(),
                    plant_friction=LuGre().scaled(scale))


def matching_scales(summary: pd.DataFrame, controller: str = "DF",
                    target_pct: float = HARDWARE_1CM_PCT) -> list[tuple[float, float]]:
    """Scales at which ``controller``'s |median steady-state error| agrees with ``target_pct``.

    "Agrees" is the reproduction table's rule: within max(2 percentage points, 25 %)
    of the target (:data:`frictionlib.thesis.AGREEMENT_ABS_PP`, ``AGREEMENT_REL``),
    since the thesis reads its values off plotted hardware runs.

    Returns
    -------
    list of (scale, signed error in %)
    """
    rows = summary[summary["controller"] == th.controller_kind(controller)]
    return [(float(r.scale), float(r.ss_error_pct)) for r in rows.itertuples()
            if th.agrees(abs(r.ss_error_pct), target_pct)]


# --------------------------------------------------------------------------------------
# Future work 1: direction-dependent friction
# --------------------------------------------------------------------------------------

def asymmetric_plant(plus: float = 0.15, minus: float = 0.15,
                     base: LuGre | None = None) -> DirectionalLuGre:
    """``base`` with F_C, F_S and σ2 × (1 + plus) for v ≥ 0 and × (1 − minus) for v < 0.

    σ0 and σ1 (the bristles at rest) stay common, as :class:`DirectionalLuGre` requires.
    """
    base = LuGre() if base is None else base
    plus = validate_number("asymmetric_plant", "plus", plus, low=-1, low_open=True,
                           allowed="relative change must be > −1")
    minus = validate_number("asymmetric_plant", "minus", minus, high=1, high_open=True,
                            allowed="relative change must be < 1")

    def scaled(f):
        return dataclasses.replace(base, Fc=base.Fc * f, Fs=base.Fs * f, sigma2=base.sigma2 * f)
    return DirectionalLuGre(scaled(1.0 + plus), scaled(1.0 - minus))


def glide_models(vs: float = 0.005, glides: pd.DataFrame | None = None) -> dict[str, Any]:
    """Controller models identified from the lab's steady glides (eq. 5.8, ERRATA E1).

    Parameters
    ----------
    vs : float
        Stribeck velocity [m/s] of the regressor (the thesis's 0.005).
    glides : pandas.DataFrame, optional
        Default :func:`frictionlib.datasets.load_glides` (40 glides, both directions).

    Returns
    -------
    dict
        ``symmetric``: LuGre from :func:`identification.fit_steady_state` on all
        glides; ``directional``: DirectionalLuGre from
        :func:`identification.fit_steady_state_directional`; ``fits``: the two fit
        objects. Where the glides cannot identify F_S it is F_C (no Stribeck drop).
    """
    g = ds.load_glides() if glides is None else glides
    sym = idf.fit_steady_state(g["v_ss"], g["F_ss"], vs)
    dirf = idf.fit_steady_state_directional(g["v_ss"], g["F_ss"], vs)
    return {"symmetric": sym.to_lugre(), "directional": dirf.to_lugre(),
            "fits": {"symmetric": sym, "directional": dirf}}


def directional_experiment(plant: FrictionModel | None = None,
                           models: Mapping[str, FrictionModel] | None = None,
                           steps: Sequence[float] = (0.01, -0.01), duration: float = 3.0,
                           phases: Sequence[float] = (0.0, 0.5), sine_duration: float = 2 * math.pi,
                           pole: complex = -10 + 10j, sample_rate: float = 5000.0) -> pd.DataFrame:
    """The new controller on a direction-dependent plant, with a symmetric or directional model.

    Steps of both signs (ideal sensing and the quantised apparatus, every 25
    cycles, a = 60 1/s) and 0.1 sin t (ideal sensing, both directions in one run).

    Parameters
    ----------
    plant : LuGre or DirectionalLuGre, optional
        Plant friction (default the lab plant's, :func:`frictionlib.labdata.shipped_plant`).
    models : dict name → LuGre or DirectionalLuGre, optional
        Controller models (default ``symmetric`` and ``directional`` of :func:`glide_models`).
    steps : sequence of float
        Step sizes [m], nonzero.
    duration : float
        Length of the step runs [s] (> 1: the steady-state window is the last second).
    phases : sequence of float
        Encoder phases of the quantised step runs.
    sine_duration : float
        Length of the sine run [s]; 0 skips it. The error is taken from t = 0.5 s.
    pole : complex
        Closed-loop poles −b1 ± b2 i (eqs. 7.47–7.48).
    sample_rate : float
        Control rate [Hz].

    Returns
    -------
    pandas.DataFrame
        Rows (model, reference, sensing, phase) with ``ss_error_pct`` (steps, signed,
        % of the step: negative = short of the target), ``ss_error_m`` [m],
        ``max_error_m`` and ``rms_error_m`` (sine, [m]).
    """
    owner = "directional_experiment"
    plant = labdata.shipped_plant().friction if plant is None else plant
    models = {k: v for k, v in glide_models().items() if k != "fits"} if models is None \
        else dict(models)
    if not models:
        raise ValueError(f"{owner}: models is empty")
    steps = tuple(validate_number(owner, "step", s, allowed="step in m") for s in steps)
    if any(s == 0 for s in steps):
        raise ValueError(f"{owner}: a step of 0 m has no steady-state error in %")
    duration = _check_duration(owner, duration)
    if duration <= 1.0:
        raise ValueError(f"{owner}: duration = {duration} s must exceed the 1 s window")
    phases = _check_phases(owner, phases)
    sine_duration = validate_number(owner, "sine_duration", sine_duration, low=0,
                                    allowed="must be >= 0 s (0 = no sine run)")
    rows = []
    for name, model in models.items():
        def make(model=model):
            return th.controller("DF", pole=pole, friction=model)
        for step in steps:
            for sens_name, phase in [("ideal", None)] + [("quantised", p) for p in phases]:
                sens = Sensing.ideal() if phase is None else th.sensing("DF", phase,
                                                                        rate=sample_rate)
                r = simulate(make(), Step(step), duration, sample_rate, sensing=sens,
                             friction=model, plant_friction=plant)
                sse = metrics.steady_state_error(r)
                rows.append(dict(model=name, reference=f"step {step * 100:+g} cm",
                                 sensing=sens_name, phase=phase, ss_error_pct=sse["percent"],
                                 ss_error_m=sse["error"], max_error_m=np.nan,
                                 rms_error_m=np.nan))
        if sine_duration > 0.5:
            r = simulate(make(), Sine(0.1, 1.0), sine_duration, sample_rate,
                         sensing=Sensing.ideal(), friction=model, plant_friction=plant)
            te = metrics.tracking_error(r, start=0.5)
            rows.append(dict(model=name, reference="0.1 sin t", sensing="ideal", phase=None,
                             ss_error_pct=np.nan, ss_error_m=np.nan, max_error_m=te["max"],
                             rms_error_m=te["rms"]))
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------
# Future work 2: the observer's integrator versus the sample rate
# --------------------------------------------------------------------------------------

def cutoff_p_dt(sample_rate: float, model: LuGre | None = None,
                cutoff: float = VELOCITY_CUTOFF) -> float:
    """p(v)·δt at the observer's cut-off speed: forward Euler on ẑ is stable only below 2.

    p(v) = |v|/g(v) (eq. 7.24) at |v| = ``cutoff`` [m/s], δt = 1/``sample_rate`` [s]
    (ERRATA "consistent facts": p ≈ 5 000 1/s at 0.1 m/s, so f > 2 500 Hz).
    """
    sample_rate = validate_number("cutoff_p_dt", "sample_rate", sample_rate, low=0,
                                  low_open=True, allowed="sample rate must be > 0 Hz")
    model = LuGre() if model is None else model
    return float(fr.lugre_p(model, cutoff)) / sample_rate


def _velocity_every(sample_rate, interval):
    return max(1, int(round(sample_rate * interval)))


def _df_sensing(velocity_every, filter_a, phase):
    """The quantised apparatus with this estimator, filtered where the new controller's is
    (:data:`frictionlib.thesis.APPARATUS`)."""
    return Sensing.quantised(velocity_every, filter_a, encoder_phase=phase,
                             filter_placement=th.APPARATUS["DF"].filter_placement)


def _tracking_row(make, sample_rate, sensing, duration, start):
    """Tracking metrics of one 0.1 sin t run; a divergent run gives NaN metrics."""
    try:
        r = simulate(make(), Sine(0.1, 1.0), duration, sample_rate, sensing=sensing)
    except SimulationError as exc:
        return dict(diverged=True, max_error_m=np.nan, rms_error_m=np.nan, z_hat_max_m=np.nan,
                    du_rms_V=np.nan, saturation=np.nan, v_est_rms_error=np.nan,
                    note=str(exc).split(":")[0]), None
    te = metrics.tracking_error(r, start=start)
    d = r.data
    late = d["t"] >= start
    return dict(diverged=False, max_error_m=te["max"], rms_error_m=te["rms"],
                z_hat_max_m=float(np.nanmax(np.abs(d["z_hat"]))),
                du_rms_V=metrics.voltage_noise(r, start=start),
                saturation=metrics.saturation_fraction(r),
                v_est_rms_error=float(np.sqrt(np.mean((d["v_est"][late] - d["v"][late]) ** 2))),
                note=""), r


def integrator_vs_rate(rates: Sequence[float] = (1000.0, 2000.0, 3000.0, 5000.0),
                       integrators: Sequence[str] = ("euler", "exact"),
                       sensings: Sequence[str] = ("ideal", "quantised"), duration: float = 3.0,
                       phases: Sequence[float] = (0.0, 0.5), velocity_interval: float = 0.005,
                       filter_a: float | None = 60.0, pole: complex = -10 + 10j,
                       start: float = 0.5) -> pd.DataFrame:
    """The new controller tracking 0.1 sin t with ẑ by forward Euler or the exact update.

    Thesis §8.2: "a higher order numerical method for integrating the friction
    observer ... may allow us to reduce the sampling frequency".
    ``DynamicFeedback(integrator="euler")`` is the thesis's forward Euler (stable
    only for p δt < 2, see :func:`cutoff_p_dt`); ``"exact"`` advances ẑ by the
    exact solution with v and e frozen over the sample (:func:`controllers.observer_step`).

    Parameters
    ----------
    rates : sequence of float
        Control rates [Hz].
    integrators : sequence of {"euler", "exact"}
    sensings : sequence of {"ideal", "quantised"}
        ``"quantised"``: the apparatus with the velocity estimated every
        ``velocity_interval`` [s] (25 cycles at 5 kHz = 5 ms, as in §7.4.3; fewer
        cycles at lower rates) and filtered with ``filter_a`` [1/s].
    duration : float
        Length of each run [s] (3 s: the reversal at t = π/2 and back to 0.1 m/s).
    phases : sequence of float
        Encoder phases of the quantised runs.
    pole : complex
        Closed-loop poles.
    start : float
        Metrics from this time [s] (skips the start from rest).

    Returns
    -------
    pandas.DataFrame
        One row per (sensing, rate, integrator, phase): ``p_dt`` at the cut-off,
        ``euler_stable`` (p δt < 2), ``diverged`` (the run left the state bounds),
        ``max_error_m``, ``rms_error_m`` [m], ``z_hat_max_m`` (compare F_S/σ0 =
        21.5 µm, Property 1), ``du_rms_V``, ``saturation``, ``v_est_rms_error`` [m/s].
    """
    owner = "integrator_vs_rate"
    rates = tuple(validate_number(owner, "rate", f, low=0, low_open=True,
                                  allowed="sample rate must be > 0 Hz") for f in rates)
    for integ in integrators:
        if integ not in ("euler", "exact"):
            raise ValueError(f"{owner}: integrator {integ!r}: expected 'euler' or 'exact'")
    for s in sensings:
        if s not in ("ideal", "quantised"):
            raise ValueError(f"{owner}: sensing {s!r}: expected 'ideal' or 'quantised'")
    duration = _check_duration(owner, duration)
    if not 0 <= start < duration:
        raise ValueError(f"{owner}: start = {start} s must lie in [0, duration)")
    phases = _check_phases(owner, phases)
    velocity_interval = validate_number(owner, "velocity_interval", velocity_interval, low=0,
                                        low_open=True, allowed="must be > 0 s")
    rows = []
    for sens_name in sensings:
        for rate in rates:
            n_every = _velocity_every(rate, velocity_interval)
            for integ in integrators:
                for phase in ([None] if sens_name == "ideal" else phases):
                    sens = Sensing.ideal() if phase is None else _df_sensing(
                        n_every, filter_a, phase)
                    row, _ = _tracking_row(
                        lambda integ=integ: th.controller("DF", pole=pole, integrator=integ),
                        rate, sens, duration, start)
                    rows.append(dict(sensing=sens_name, rate=rate, integrator=integ,
                                     phase=phase,
                                     velocity_every=None if phase is None else n_every,
                                     p_dt=cutoff_p_dt(rate), euler_stable=cutoff_p_dt(rate) < 2,
                                     **row))
    return pd.DataFrame(rows)


def integrator_pair(sample_rate: float, duration: float = 1.5, sensing: str = "ideal",
                    phase: float = 0.5, velocity_interval: float = 0.005,
                    filter_a: float | None = 60.0, pole: complex = -10 + 10j) -> dict[str, Any]:
    """Euler and exact runs of :func:`integrator_vs_rate` at one rate (for a widget).

    Returns
    -------
    dict integrator → (SimulationResult or None if it diverged, metrics row dict)
    """
    if sensing not in ("ideal", "quantised"):
        raise ValueError(f"integrator_pair: sensing {sensing!r}: expected 'ideal' or 'quantised'")
    sample_rate = validate_number("integrator_pair", "sample_rate", sample_rate, low=0,
                                  low_open=True, allowed="sample rate must be > 0 Hz")
    sens = Sensing.ideal() if sensing == "ideal" else _df_sensing(
        _velocity_every(sample_rate, velocity_interval), filter_a, phase)
    out = {}
    for integ in ("euler", "exact"):
        row, r = _tracking_row(lambda integ=integ: th.controller("DF", pole=pole,
                                                                 integrator=integ),
                               sample_rate, sens, _check_duration("integrator_pair", duration),
                               min(0.5, duration / 2))
        out[integ] = (r, row)
    return out


# --------------------------------------------------------------------------------------
# Future work 3: velocity estimation
# --------------------------------------------------------------------------------------

#: Velocity estimators: name → (cycles per estimate N, filter constant a [1/s] or None).
#: At 5 kHz: raw difference every cycle; every 25 cycles (5 ms); the E4 low-pass with
#: a = 60 1/s on the raw difference; both (the thesis's §7.4.3 setting).
VELOCITY_VARIANTS: dict[str, tuple[int, float | None]] = {
    "raw": (1, None), "decimation": (25, None), "filter": (1, 60.0), "both": (25, 60.0)}


def velocity_variants(variants: Mapping[str, tuple[int, float | None]] | None = None,
                      duration: float = 3.0, phases: Sequence[float] = (0.0, 0.5),
                      sample_rate: float = 5000.0, pole: complex = -10 + 10j, start: float = 0.5,
                      step: float = 0.01) -> pd.DataFrame:
    """The new controller with each velocity estimator: tracking 0.1 sin t and a step.

    Parameters
    ----------
    variants : dict name → (N, a), optional
        Default :data:`VELOCITY_VARIANTS` (``Sensing.quantised(N, a)``).
    duration : float
        Length of each run [s].
    phases : sequence of float
        Encoder phases.
    sample_rate : float
        Control rate [Hz].
    pole : complex
        Closed-loop poles of the new controller.
    start : float
        Tracking metrics from this time [s].
    step : float or None
        Also run a step of this size [m] (steady-state error, voltage noise at rest);
        None skips it.

    Returns
    -------
    pandas.DataFrame
        One row per (variant, phase): ``N``, ``a``, tracking ``max_error_m``,
        ``rms_error_m``, ``du_rms_V`` (RMS of Δu, :func:`metrics.voltage_noise`),
        ``v_est_rms_error`` [m/s], ``saturation``; for the step ``step_ss_error_pct``
        and ``step_du_rms_V`` (from t = 1 s).
    """
    owner = "velocity_variants"
    variants = dict(VELOCITY_VARIANTS if variants is None else variants)
    if not variants:
        raise ValueError(f"{owner}: variants is empty")
    duration = _check_duration(owner, duration)
    phases = _check_phases(owner, phases)
    rows = []
    for name, (n_every, a) in variants.items():
        for phase in phases:
            sens = _df_sensing(n_every, a, phase)
            row, _ = _tracking_row(lambda: th.controller("DF", pole=pole), sample_rate, sens,
                                   duration, start)
            out = dict(variant=name, N=n_every, a=a, phase=phase, **row)
            if step is not None:
                r = simulate(th.controller("DF", pole=pole), Step(step), duration, sample_rate,
                             sensing=sens)
                out.update(step_ss_error_pct=metrics.steady_state_error(r)["percent"],
                           step_du_rms_V=metrics.voltage_noise(r, start=1.0))
            rows.append(out)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------
# Summaries for the notebook's tables
# --------------------------------------------------------------------------------------

def directional_summary(table: pd.DataFrame) -> pd.DataFrame:
    """|steady-state error| [%] per model and reference: median over ideal and quantised runs.

    Returns a DataFrame indexed by (model, sensing) with one column per step reference.
    """
    steps = table[table["reference"].str.startswith("step")].copy()
    steps["abs_error_pct"] = steps["ss_error_pct"].abs()
    return steps.pivot_table(index=["model", "sensing"], columns="reference",
                             values="abs_error_pct", aggfunc="median")


def integrator_summary(table: pd.DataFrame, column: str = "max_error_m") -> pd.DataFrame:
    """Median over encoder phases of ``column`` per (sensing, rate) and integrator."""
    return table.pivot_table(index=["sensing", "rate"], columns="integrator", values=column,
                             aggfunc="median")


def lowest_rate(table: pd.DataFrame, sensing: str, integrator: str,
                reference: tuple[float, str] = (5000.0, "euler"), tolerance: float = 1.25,
                column: str = "max_error_m", z_hat_bound: float = 2.0) -> float:
    """Lowest rate at which ``integrator`` does as well as the reference setting.

    "As well": the median over phases of ``column`` is at most ``tolerance`` × that of
    the ``reference`` (rate [Hz], integrator) — the thesis's 5 kHz Euler by default —
    and the observer stayed physical in every run: max |ẑ| ≤ ``z_hat_bound`` × F_S/σ0
    (Property 1), no divergence. (With quantised sensing the max error is set by the
    stick at the reversal, so an unstable observer that saturates the voltage can
    still show a small max error; the ẑ bound catches it.)

    Returns the rate [Hz] or NaN if none qualifies.
    """
    summary = integrator_summary(table, column)
    if (sensing, reference[0]) not in summary.index or reference[1] not in summary.columns:
        raise ValueError(f"lowest_rate: the table has no {reference} run with {sensing} sensing")
    target = summary.loc[(sensing, reference[0]), reference[1]]
    z_max = integrator_summary(table, "z_hat_max_m").loc[sensing][integrator]
    sub = table[(table["sensing"] == sensing) & (table["integrator"] == integrator)]
    physical = sub.groupby("rate").apply(
        lambda g: bool((~g["diverged"]).all() and (g["z_hat_max_m"] <= z_hat_bound
                                                    * LuGre().z_max).all()),
        include_groups=False)
    good = summary.loc[sensing][integrator] <= tolerance * target
    rates = [float(f) for f, ok in good.items() if ok and physical[f] and np.isfinite(z_max[f])]
    return min(rates) if rates else math.nan


def velocity_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Median over encoder phases of each velocity variant's metrics (mm, V, mm/s, %)."""
    cols = {"max_error_m": "max_error_mm", "rms_error_m": "rms_error_mm",
            "du_rms_V": "du_rms_V", "v_est_rms_error": "v_est_error_mm_s"}
    if "step_ss_error_pct" in table.columns:
        cols["step_ss_error_pct"] = "step_ss_error_pct"
    g = table.groupby("variant", sort=False)[list(cols)].median().rename(columns=cols)
    for c in ("max_error_mm", "rms_error_mm", "v_est_error_mm_s"):
        g[c] *= 1e3
    first = table.groupby("variant", sort=False)[["N", "a"]].first()
    g.insert(0, "a", first["a"])
    g.insert(0, "N", first["N"])
    g.insert(0, "estimator", [f"N = {n}, " + ("no filter" if pd.isna(a) else f"a = {a:g} 1/s")
                              for n, a in zip(first["N"], first["a"])])
    return g
