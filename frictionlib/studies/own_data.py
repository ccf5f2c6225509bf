"""Experiments of notebook 05b: a LuGre model from your own record (thesis ch. 5 and beyond).

Everything here calls :mod:`frictionlib.identification` (records, :func:`identify`,
validation) and :mod:`frictionlib.datasets`, and returns data:

- the simulated lab data (:mod:`frictionlib.labdata`, with its truth file):
  :func:`lab_identification`, :func:`truth_values`, :func:`truth_table`,
  :func:`lab_validation`, :func:`malformed_examples`, :func:`fine_encoder_record`;
- the EMPS benchmark (Janot, Gautier, Brunot 2019), a real servo under a
  position/velocity cascade: :class:`~frictionlib.controllers.EmpsCascade` and
  :func:`emps_control_law`
  (the drive's control law, checked against the logged ``vir``),
  :func:`emps_fit` (models identified by closed-loop output error, cached
  in ``frictionlib/data/emps_*_fit.json``) and :func:`emps_comparison` (the
  published-style IDIM-LS Coulomb + viscous model, the same structure fitted
  by output error, and a LuGre model with the Stribeck drop: force
  prediction and closed-loop position). The EMPS functions return None,
  printing where to get the data, when the files are absent.

``python -m frictionlib emps`` prints the EMPS comparison table (:func:`configure_cli`,
:func:`run_cli`); ``--refit`` identifies the two output-error models again first (two
closed-loop output-error fits from the seeded starts of :data:`EMPS_FIT_SETTINGS`), and only
``--write-package-data`` lets it replace the cached fits in ``frictionlib/data/``
(``--cache-dir`` keeps them in a folder of your own instead).

SI units throughout: m, m/s, N, V, kg, s.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import datasets as ds
from .. import identification as idf
from .. import text
from ..controllers import EmpsCascade
from ..params import Cart, DirectionalLuGre, LuGre, Sensing, validate_number
from ..records import Record

__all__ = ["LAB_PLANT_NOTE", "lab_identification", "truth_values", "truth_table",
           "lab_validation", "malformed_examples", "fine_encoder_record",
           "emps_controller", "ControlLawCheck", "emps_control_law", "cascade_stiffness",
           "EMPS_CACHE", "EMPS_FIT_SETTINGS", "emps_fit", "EMPS_MODELS",
           "EmpsComparison", "emps_comparison", "markdown_table", "configure_cli", "run_cli"]

#: What the lab data are (shown beside every lab result).
LAB_PLANT_NOTE: str = ("simulated measurements of the frictionlib lab plant (frictionlib.labdata), "
                  "not the thesis's recordings: friction higher for v > 0, a position ripple "
                  "the LuGre model does not have, a 45.4 µm encoder count, an 8-bit DAC")

#: Where :func:`emps_fit` keeps its identified models (written by ``--refit``).
EMPS_CACHE: dict[str, Path] = {
    name: Path(__file__).resolve().parent.parent / "data" / f"emps_{name}_fit.json"
    for name in ("lugre", "coulomb")}

#: The output-error settings of the cached EMPS fit.
EMPS_FIT_SETTINGS: dict[str, Any] = dict(offset=True, starts=3, seed=0)


# ---------------------------------------------------------------------------------------
# The simulated lab data
# ---------------------------------------------------------------------------------------

def lab_identification(records: Sequence[str] = ("sine",), *, directional: bool = True,
                       glides: bool = True, starts: int = 1, seed: int = 0,
                       **kwargs: Any) -> idf.Identification:
    """:func:`identification.identify` on lab records (and the lab glides for stage i).

    Parameters
    ----------
    records : sequence of str
        Keys of :data:`frictionlib.datasets.LAB_RECORDS`.
    directional : bool
        Friction per direction (the lab plant's friction is higher for v > 0).
    glides : bool
        Use the 40 lab glides (``lab_glides.csv``) for the steady-state stage.
    starts, seed
        Output-error starts and their seed.
    **kwargs
        Passed to :func:`identification.identify`.

    Returns
    -------
    identification.Identification
    """
    recs = [ds.lab_record(name) for name in records]
    return idf.identify(recs, directional=directional,
                        glides=ds.load_glides() if glides else None, starts=starts, seed=seed,
                        **kwargs)


def truth_values(directional: bool = True) -> dict[str, float]:
    """The lab plant's true parameters (``lab_truth.json``) by :func:`identification.identify`'s
    names; for a symmetric fit the two directions' mean (the plant has no single value).

    Examples
    --------
    >>> t = truth_values()
    >>> t["m"], t["Fc_pos"], t["Fc_neg"]
    (2.1, 2.3, 1.8)
    """
    truth = ds.load_lab_truth()
    pos, neg = truth["friction"]["positive"], truth["friction"]["negative"]
    out = {"m": truth["cart"]["m"], "sigma0": pos["sigma0"], "sigma1": pos["sigma1"]}
    for p in ("sigma2", "Fc", "Fs", "vs"):
        if directional:
            out[f"{p}_pos"], out[f"{p}_neg"] = pos[p], neg[p]
        else:
            out[p] = 0.5 * (pos[p] + neg[p])
    return out


def truth_table(fit: idf.Identification) -> pd.DataFrame:
    """Estimates beside the lab plant's truth: is the truth inside the 95 % interval?

    Parameters
    ----------
    fit : identification.Identification
        Of lab records.

    Returns
    -------
    pandas.DataFrame
        Index parameter label; columns ``truth``, ``estimate``, ``95 % interval``,
        ``truth inside``, ``verdict`` — all text ("yes"/"no", and "—" where the
        verdict is "not identifiable", which claims no interval).
    """
    if not isinstance(fit, idf.Identification):
        raise ValueError(f"truth_table: fit = {fit!r} must come from identify()")
    # The lab's DAC holds each sample from its time stamp: no input delay.
    truth = {**truth_values(fit.settings["directional"]), "delay": 0.0}
    rows = []
    for name, p in fit.parameters.iterrows():
        claims = p.verdict in idf.VERDICTS[:2]
        inside = (p.lower <= truth[name] <= p.upper) if claims else None
        rows.append({"parameter": p.label, "truth": text.fmt_number(truth[name], ".4g"),
                     "estimate": (text.fmt_number(p.estimate, ".4g") if claims
                                  else f"({text.fmt_number(p.estimate, '.3g')})"),
                     "95 % interval": text.interval_text(p.lower, p.upper) if claims else "—",
                     "truth inside": "—" if inside is None else ("yes" if inside else "no"),
                     "verdict": p.verdict})
    return pd.DataFrame(rows).set_index("parameter")


def lab_validation(fit: idf.Identification,
                   records: Sequence[str] = ("ramp", "decreasing")) -> pd.DataFrame:
    """Fit metrics of an identified model on other lab records (cross-validation).

    Returns
    -------
    pandas.DataFrame
        One :class:`identification.FitMetrics` row per record.
    """
    rows = [fit.validate(ds.lab_record(name)).as_row() for name in records]
    return pd.DataFrame(rows).set_index("record")


def malformed_examples() -> pd.DataFrame:
    """What :class:`identification.Record` says about broken copies of the lab sine log.

    Returns
    -------
    pandas.DataFrame
        ``case`` and the ``ValueError`` message each broken frame raises.
    """
    good = ds.load_lab("open_loop_sine")
    cols = {"t": "t", "x": "x_meas", "u": "u"}
    cases = {}
    cases["missing column"] = good.drop(columns="u")
    nan = good.copy()
    nan.loc[1234, "x_meas"] = np.nan
    cases["a missing value in the position"] = nan
    back = good.copy()
    back.loc[500, "t"] = back.loc[498, "t"]
    cases["time goes backwards"] = back
    gap = good.drop(index=range(2000, 2010)).reset_index(drop=True)
    cases["ten samples missing"] = gap
    const = good.copy()
    const["u"] = 3.0
    cases["constant input"] = const
    cases["too short"] = good.iloc[:20]
    rows = []
    for case, frame in cases.items():
        try:
            Record.from_frame(frame, cols, K=0.667)
            message = "accepted"
        except ValueError as exc:
            message = str(exc)
        rows.append({"case": case, "message": message})
    return pd.DataFrame(rows).set_index("case")


def fine_encoder_record(resolution: float = 1e-7, *, duration: float = 3.0,
                        friction: LuGre | DirectionalLuGre | None = None,
                        cart: Cart | None = None, encoder_phase: float = 0.0) -> Record:
    """A simulated open-loop record of the thesis's model read by a fine encoder.

    The counterpart of the lab data with an encoder that *can* see presliding
    (EMPS-like counts of 0.1 µm against the 21.5 µm presliding range): a
    force of +1.2 N for 0.25 s, −1.2 N for 0.25 s (both below F_S: pure
    presliding), then 4 sin(2π · 0.8 t) N (sliding both ways).

    Parameters
    ----------
    resolution : float
        One encoder count [m], > 0.
    duration : float
        [s], > 0.5.
    friction, cart
        The plant (default the thesis's §5.4 model and cart).
    encoder_phase : float
        In [0, 1).

    Returns
    -------
    identification.Record
    """
    resolution = validate_number("fine_encoder_record", "resolution", resolution, low=0,
                                 low_open=True, allowed="one count must be > 0 m")
    friction = LuGre() if friction is None else friction
    cart = Cart() if cart is None else cart

    def force(t: float) -> float:
        if t < 0.25:
            return 1.2
        if t < 0.5:
            return -1.2
        return 4.0 * math.sin(2 * math.pi * 0.8 * (t - 0.5))

    from ..simulation import simulate_open_loop

    sensing = Sensing(counts_per_rev=1, pulley_radius=resolution / (2 * math.pi),
                      dac_bits=None, encoder_phase=encoder_phase)
    d = simulate_open_loop(lambda t: force(t) / cart.K, duration, 1000.0, friction=friction,
                           cart=cart, sensing=sensing).data
    return Record(t=d["t"].to_numpy(), x=d["x_meas"].to_numpy(), u=d["u"].to_numpy(),
                      K=cart.K, resolution=resolution,
                      name=f"simulated, {resolution * 1e6:g} µm encoder")


# ---------------------------------------------------------------------------------------
# EMPS: the drive's cascade, checked against the log
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ControlLawCheck:
    """The cascade law of :class:`~frictionlib.controllers.EmpsCascade` against a logged ``vir``.

    Attributes
    ----------
    file : str
    rms : float
        RMS of logged − law [V] (after the pulses, if any).
    max_abs : float
        Largest |logged − law| [V].
    relative : float
        rms / RMS of the logged vir [%].
    pulse_gain : float or None
        Least-squares factor from ``pulses_N`` to the voltage it adds to vir
        [V per unit of pulses_N]; None without pulses.
    samples : int
        Samples compared (from the third on: the estimate needs two past positions).
    """

    file: str
    rms: float
    max_abs: float
    relative: float
    pulse_gain: float | None
    samples: int

    def sentence(self) -> str:
        """The check in words."""
        pulses = ("" if self.pulse_gain is None else
                  f" after adding {self.pulse_gain:.4g} V per unit of pulses_N")
        return (f"{self.file}: the cascade law reproduces the logged vir to {self.rms * 1e3:.3g} "
                f"mV RMS ({self.relative:.2g} % of its RMS; largest difference "
                f"{self.max_abs * 1e3:.3g} mV){pulses}, over {self.samples} samples")


def emps_control_law(data: ds.EmpsData) -> ControlLawCheck:
    """Check the cascade ``kv (kp (qg − qm) − v̂)`` with the two-tap v̂ against the logged vir.

    Parameters
    ----------
    data : datasets.EmpsData

    Returns
    -------
    ControlLawCheck
    """
    if not isinstance(data, ds.EmpsData):
        raise ValueError(f"emps_control_law: data = {data!r} must come from datasets.load_emps")
    q, dt = data.qm, float(np.median(np.diff(data.t)))
    k = np.arange(2, q.size)
    law = data.kv * (data.kp * (data.qg[k] - q[k]) - (q[k] - q[k - 2]) / (2.0 * dt))
    diff = data.vir[k] - law
    gain = None
    if data.pulses is not None and np.any(data.pulses != 0):
        p = data.pulses[k]
        gain = float(p @ diff / (p @ p))
        diff = diff - gain * p
    rms = float(np.sqrt(np.mean(diff**2)))
    return ControlLawCheck(file=Path(data.source).name, rms=rms,
                           max_abs=float(np.max(np.abs(diff))),
                           relative=100.0 * rms / float(np.sqrt(np.mean(data.vir**2))),
                           pulse_gain=gain, samples=int(k.size))


def emps_controller(data: ds.EmpsData) -> Callable[[Record], EmpsCascade]:
    """``controller(record)`` factory for :func:`identification.identify`/`simulate_record`.

    The cascade of :class:`~frictionlib.controllers.EmpsCascade` with the file's kp, kv, its
    reference
    (the record's ``x_ref``) and, for the validation file, its pulses scaled
    by the gain :func:`emps_control_law` finds in the log.
    """
    check = emps_control_law(data)
    pulses = (None if check.pulse_gain is None or data.pulses is None
              else check.pulse_gain * data.pulses)

    def make(record: Record) -> EmpsCascade:
        if record.x_ref is None:
            raise ValueError(f"emps_controller: record {record.name!r} has no reference "
                             "position x_ref; the cascade follows the record's x_ref (a "
                             "closed-loop EMPS record has one)")
        return EmpsCascade(data.kp, data.kv, record.x_ref, pulses)

    return make


def cascade_stiffness(kp: float, kv: float, gtau: float) -> float:
    """Static stiffness of the cascade at standstill, ``gtau · kv · kp`` [N/m].

    A position error e [m] at rest (v̂ = 0) makes the drive push with
    ``gtau kv kp e`` [N].

    Examples
    --------
    >>> round(cascade_stiffness(160.18, 243.45, 35.15) / 1e6, 3)      # MN/m
    1.371
    """
    kp = validate_number("cascade_stiffness", "kp", kp, low=0, low_open=True,
                         allowed="must be > 0 1/s")
    kv = validate_number("cascade_stiffness", "kv", kv, low=0, low_open=True,
                         allowed="must be > 0 V/(m/s)")
    gtau = validate_number("cascade_stiffness", "gtau", gtau, low=0, low_open=True,
                           allowed="must be > 0 N/V")
    return gtau * kv * kp


def _sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


#: The command that identifies the cached EMPS fits again (their provenance in the metadata).
EMPS_REFIT_COMMAND: str = "python -m frictionlib emps --refit --write-package-data"


def _emps_cache(structure: str, cache_dir: str | Path | None) -> Path:
    """Where the fit of ``structure`` is kept: the package's file or the same name in a folder."""
    if cache_dir is None:
        return EMPS_CACHE[structure]
    return Path(cache_dir) / EMPS_CACHE[structure].name


def emps_fit(structure: str = "lugre", refit: bool = False, *,
             cache_dir: str | Path | None = None,
             progress: Callable[[str], Any] | None = None,
             write_package_data: bool = False) -> idf.IdentifiedModel | None:
    """A model identified on the EMPS estimation file by closed-loop output error.

    :func:`identification.identify` on ``DATA_EMPS.mat`` with the drive's
    cascade in the loop (:func:`emps_controller`), an offset force and 3
    seeded starts (:data:`EMPS_FIT_SETTINGS`); ``structure`` picks the model:
    ``"lugre"`` (LuGre with the Stribeck drop) or ``"coulomb"`` (F_S = F_C:
    the IDIM-LS structure, Coulomb + viscous + offset, with LuGre's bristles,
    fitted by the same criterion as the LuGre model — the fair contender).
    A fit simulates the whole closed-loop record at every step of every start, so its result
    is kept in
    ``frictionlib/data/`` (:data:`EMPS_CACHE`) with the SHA-256 of the data
    file and the starts' RMS errors; it is identified again when asked
    (``refit``) or when the file's checksum differs.

    A new fit is written only where the caller says: into ``cache_dir`` (a folder of
    the caller's, created if needed), or over the package's own file with
    ``write_package_data=True``; otherwise it is returned without being saved (and the
    next call identifies it again).

    Parameters
    ----------
    structure : {"lugre", "coulomb"}
    refit : bool
        Identify again even when the cache matches the data.
    cache_dir : str or Path, optional
        Read and write the fit here instead of ``frictionlib/data/``.
    progress : callable, optional
        ``progress(message)`` during a fit (:func:`frictionlib.identification.identify`'s).
    write_package_data : bool
        Allow a new fit to replace the package's cached file (no ``cache_dir``).

    Returns
    -------
    identification.IdentifiedModel or None
        None (with the download hint printed) when the EMPS files are absent.
    """
    if structure not in EMPS_CACHE:
        raise ValueError(f"emps_fit: structure = {structure!r}; allowed: "
                         f"{', '.join(EMPS_CACHE)}")
    if cache_dir is not None and write_package_data:
        raise ValueError("emps_fit: give cache_dir (your folder) or write_package_data=True "
                         "(frictionlib/data), not both")
    try:
        est = ds.load_emps("estimation")
    except FileNotFoundError as exc:
        print(f"EMPS data not available — skipped.\n{exc}")
        return None
    digest = _sha256(est.source)
    cache = _emps_cache(structure, cache_dir)
    if not refit and cache.is_file():
        model = idf.load_model(cache)
        if model.metadata.get("source_sha256") == digest:
            return model
        print(f"{cache.name} was identified from another {Path(est.source).name} "
              "(checksum differs): identifying again (a closed-loop output-error fit)")
    fit = idf.identify(est.to_record(), controller=emps_controller(est), progress=progress,
                       stribeck=(structure == "lugre"), **EMPS_FIT_SETTINGS)
    metadata = {
        "source": Path(est.source).name, "source_sha256": digest,
        "command": EMPS_REFIT_COMMAND,
        "data": "EMPS benchmark, Janot, Gautier, Brunot 2019 (estimation file DATA_EMPS.mat)",
        "starts_rms_um": [float(v) for v in fit.starts["RMS error [µm]"]]}
    if cache_dir is None and not write_package_data:
        print(f"the new {structure} fit is not saved: frictionlib/data/{cache.name} is package "
              "data, replaced only with write_package_data=True (--write-package-data); "
              "cache_dir= (--cache-dir) keeps it in a folder of yours")
        # Through JSON, as a saved and reloaded file would be: the same numbers either way.
        doc = json.loads(json.dumps(idf.model_document(fit, metadata=metadata),
                                    allow_nan=False))
        return idf.model_from_document(doc, f"emps_fit({structure!r})")
    cache.parent.mkdir(parents=True, exist_ok=True)
    idf.save_model(fit, cache, metadata=metadata)
    return idf.load_model(cache)


@dataclass(frozen=True)
class EmpsComparison:
    """Three models of the EMPS friction, identified on the estimation file, judged on both.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per model: force prediction error on the validation file
        [%] (direct validation: the force from the measured motion), and
        the closed-loop simulation of each file with the drive's cascade
        against the measured position: RMS error [µm], largest error [µm],
        relative error ‖qm − q_sim‖/‖qm‖ [%]; and the spread of the
        output-error starts.
    control_law : tuple of ControlLawCheck
        The cascade law against both files' logged vir.
    idim : identification.IdimFit
    models : dict
        Row name → identification.IdentifiedModel of the two output-error fits.
    parameters : pandas.DataFrame
        The models' parameters side by side (verdicts of the output-error fits).
    closed_loop : pandas.DataFrame
        Validation file: ``t`` [s], ``qm`` [m] and each model's simulated
        position error [m] (for plots).
    tracking_rms : dict
        File kind → RMS of the measured tracking error qg − qm [m], the scale
        against which the simulation errors are small or not.
    """

    table: pd.DataFrame
    control_law: tuple
    idim: idf.IdimFit
    models: dict
    parameters: pd.DataFrame
    closed_loop: pd.DataFrame
    tracking_rms: dict


#: Row names of :attr:`EmpsComparison.table`.
EMPS_MODELS: dict[str, str] = {
    "idim": "IDIM-LS (published recipe): Coulomb + viscous + offset",
    "coulomb": "Coulomb + viscous + offset, closed-loop output error",
    "lugre": "LuGre with Stribeck + offset, closed-loop output error",
}


def emps_comparison(refit: bool = False, *, cache_dir: str | Path | None = None,
                    write_package_data: bool = False) -> EmpsComparison | None:
    """IDIM-LS against output-error Coulomb and LuGre models on the EMPS benchmark.

    All three come from the estimation file: the published-style IDIM-LS
    (force equation error, :func:`identification.idim_ls`) and two
    closed-loop output-error fits (:func:`emps_fit`), one with the same
    Coulomb + viscous structure and one LuGre with the Stribeck drop, so that
    the table separates what the criterion buys from what the model buys.
    All are judged by (a) the force they predict from the measured motion
    of the validation file (with its pulses) and (b) the position they give
    in closed loop with the drive's cascade (verified against the logged vir,
    :func:`emps_control_law`), on both files.

    Parameters
    ----------
    refit : bool
        Identify the output-error models again instead of using the cache.
    cache_dir, write_package_data
        Where a new fit may be kept (see :func:`emps_fit`); by default it is not saved.

    Returns
    -------
    EmpsComparison or None
        None when the EMPS files are absent (the reason is printed).
    """
    pair = ds.load_emps_pair("this comparison")
    if pair is None:
        return None
    est, val = pair
    idim = idf.idim_ls(est.t, est.qm, est.force)
    fitted: dict[str, idf.IdentifiedModel] = {}
    for key in ("coulomb", "lugre"):
        model = emps_fit(key, refit, cache_dir=cache_dir, write_package_data=write_package_data)
        if model is None:          # the files went missing between the two reads
            return None
        fitted[key] = model
    models: dict[str, tuple[LuGre | DirectionalLuGre, Cart, float]] = {
        "idim": idim.to_lugre(ds.EMPS_COUNT)}
    models.update({k: (m.friction, m.cart, m.offset) for k, m in fitted.items()})
    records = {"estimation": est.to_record(), "validation": val.to_record()}
    controllers = {"estimation": emps_controller(est), "validation": emps_controller(val)}
    rows, errors = [], {"t": val.t, "qm": val.qm}
    for key, (friction, cart, offset) in models.items():
        if key == "idim":
            force = idf.idim_predict(idim, val.t, val.qm, val.force).relative_error
            spread = "one solution (linear least squares)"
        else:
            force = idf.predict_force(friction, cart, records["validation"],
                                      offset=offset).relative_error
            rms = fitted[key].metadata.get("starts_rms_um", [])
            spread = (f"{len(rms)} starts: RMS {min(rms):.4g} to {max(rms):.4g} µm"
                      if rms else "—")
        row = {"model": EMPS_MODELS[key], "force prediction error, validation [%]": 100 * force}
        for kind in ("validation", "estimation"):
            rec = records[kind]
            x_sim = idf.simulate_record(rec, friction, cart, offset=offset,
                                        controller=controllers[kind])
            m = idf.fit_metrics(rec.x, x_sim, kind)
            row[f"closed loop, {kind}: RMS error [µm]"] = m.rms * 1e6
            row[f"closed loop, {kind}: max error [µm]"] = m.max_abs * 1e6
            row[f"closed loop, {kind}: relative error [%]"] = m.relative
            if kind == "validation":
                errors[key] = x_sim - rec.x
        row["output-error starts (estimation)"] = spread
        rows.append(row)
    th = idim.as_dict()
    labels = (("m [kg]", "M", "m"), ("σ2 = Fv [N·s/m]", "Fv", "sigma2"),
              ("F_C [N]", "Fc", "Fc"), ("F_S [N]", None, "Fs"), ("v_s [m/s]", None, "vs"),
              ("σ0 [N/m]", None, "sigma0"), ("σ1 [N·s/m]", None, "sigma1"),
              ("offset [N]", "offset", "offset"))
    par_rows = []
    for label, idim_name, name in labels:
        row = {"parameter": label,
               "IDIM-LS": "—" if idim_name is None else text.fmt_number(th[idim_name], ".5g")}
        for key, model in fitted.items():
            p = {q["name"]: q for q in model.parameters}.get(name)
            short = "Coulomb OE" if key == "coulomb" else "LuGre OE"
            if p is None:
                row[short] = "— (F_S = F_C)" if name in ("Fs", "vs") else "—"
            elif p["verdict"] in idf.VERDICTS[:2]:
                row[short] = (f"{text.fmt_number(p['estimate'], '.5g')} "
                              f"{text.interval_text(p['lower'], p['upper'])}, {p['verdict']}")
            else:
                row[short] = f"({p['estimate']:.3g}) {p['verdict']}: {p['why']}"
        par_rows.append(row)
    return EmpsComparison(table=pd.DataFrame(rows).set_index("model"),
                          control_law=(emps_control_law(est), emps_control_law(val)),
                          idim=idim, models={EMPS_MODELS[k]: m for k, m in fitted.items()},
                          parameters=pd.DataFrame(par_rows).set_index("parameter"),
                          closed_loop=pd.DataFrame(errors),
                          tracking_rms={k: float(np.sqrt(np.mean((r.x_ref - r.x) ** 2)))
                                        for k, r in records.items()})


def markdown_table(comparison: EmpsComparison) -> str:
    """The comparison as a Markdown table (the README's), numbers as computed.

    Parameters
    ----------
    comparison : EmpsComparison

    Returns
    -------
    str
    """
    t = comparison.table
    cols = [("force prediction error, validation [%]", "force prediction error, validation",
             "{:.2f} %"),
            ("closed loop, validation: RMS error [µm]", "closed-loop RMS error, validation",
             "{:.3f} µm"),
            ("closed loop, validation: max error [µm]", "largest error, validation", "{:.1f} µm"),
            ("closed loop, validation: relative error [%]", "‖qm − q_sim‖/‖qm‖, validation",
             "{:.5f} %"),
            ("closed loop, estimation: RMS error [µm]", "closed-loop RMS error, estimation",
             "{:.3f} µm"),
            ("output-error starts (estimation)", "spread of the starts", "{}")]
    return text.markdown_table(["model", *(c[1] for c in cols)],
                               ([model, *(fmt.format(row[key]) for key, _, fmt in cols)]
                                for model, row in t.iterrows()))


def configure_cli(parser: argparse.ArgumentParser) -> None:
    """Options of ``python -m frictionlib emps`` (see :func:`run_cli`)."""
    parser.add_argument("--refit", action="store_true",
                        help="identify the two output-error models again (closed-loop "
                             "output-error fits from seeded starts) instead of reading the "
                             "cached fits")
    parser.add_argument("--write-package-data", action="store_true",
                        help="let the new fits replace frictionlib/data/emps_*_fit.json (the "
                             "package's cache; without this flag they are not saved)")
    parser.add_argument("--cache-dir", default=None, metavar="DIR",
                        help="read and write the fits in DIR instead of frictionlib/data")
    parser.add_argument("--markdown", action="store_true",
                        help="print the comparison as the README's Markdown table")


def run_cli(args: argparse.Namespace) -> int:
    """Print the EMPS comparison; exit status 1 without the EMPS files, 2 on bad options."""
    try:
        comp = emps_comparison(refit=args.refit, cache_dir=args.cache_dir,
                               write_package_data=args.write_package_data)
    except ValueError as exc:
        print(f"python -m frictionlib emps: error: {exc}", file=sys.stderr)
        return 2
    if comp is None:
        return 1
    for check in comp.control_law:
        print(check.sentence())
    print("measured tracking error qg − qm: " + ", ".join(
        f"{v * 1e6:.1f} µm RMS ({k} file)" for k, v in comp.tracking_rms.items()))
    print()
    if args.markdown:
        print(markdown_table(comp))
        return 0
    with pd.option_context("display.width", 200, "display.max_colwidth", 80):
        print(comp.parameters.to_string())
        print()
        print(comp.table.T.to_string(float_format=lambda v: f"{v:.4g}"))
    return 0
