"""Loaders for the lab data shipped with the package and for the external EMPS benchmark.

The lab files live in the package data folder ``frictionlib/data/`` and are
found through :mod:`importlib.resources`, so they load the same way from a
source checkout, an editable install or a wheel. They are *simulated*
measurements of a deliberately imperfect "lab plant" (see
``frictionlib/data/README.md`` and :mod:`frictionlib.labdata`), not the
thesis's recordings.

The EMPS benchmark (Janot, Gautier, Brunot 2019) is not redistributed with the
package: :func:`load_emps` reads its two ``.mat`` files from
``$FRICTIONLIB_EMPS_DIR`` or from ``<repository>/data/external/emps/``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .records import Record

__all__ = ["LAB_FILES", "lab_data_path", "load_lab", "load_glides", "load_velocity_step",
           "load_open_loop", "load_presliding", "load_lab_truth", "LAB_RECORDS", "lab_record",
           "EmpsData", "EMPS_FILES", "EMPS_ENV_VAR", "EMPS_COUNT", "emps_dir", "load_emps",
           "load_emps_record", "load_emps_pair"]

#: Lab data files by short name (all in the package folder ``frictionlib/data``).
LAB_FILES: dict[str, str] = {
    "glides": "lab_glides.csv",
    "velocity_step": "lab_velocity_step.csv",
    "open_loop_ramp": "lab_open_loop_ramp.csv",
    "open_loop_decreasing": "lab_open_loop_decreasing.csv",
    "open_loop_sine": "lab_open_loop_sine.csv",
    "presliding": "lab_presliding.csv",
}

#: Open-loop logs by the name used in :func:`load_open_loop` (figs. 5.2–5.4).
OPEN_LOOP_KINDS = {"ramp": "open_loop_ramp", "decreasing": "open_loop_decreasing",
                   "sine": "open_loop_sine"}

TRUTH_FILE = "lab_truth.json"

#: The two benchmark files by ``kind``.
EMPS_FILES: dict[str, str] = {"estimation": "DATA_EMPS.mat", "validation": "DATA_EMPS_PULSES.mat"}

#: Environment variable naming the folder that holds the EMPS ``.mat`` files.
EMPS_ENV_VAR: str = "FRICTIONLIB_EMPS_DIR"

#: One count of the EMPS encoder on the load side [m]: 50 000 counts per revolution of the
#: drive, 5·10⁻⁸ m (the data set's description).
EMPS_COUNT: float = 5e-8

#: Lab time series that :func:`lab_record` turns into identification records: name → file key.
LAB_RECORDS: dict[str, str] = {"ramp": "open_loop_ramp", "decreasing": "open_loop_decreasing",
               "sine": "open_loop_sine", "step": "velocity_step", "presliding": "presliding"}


def lab_data_path(name: str) -> Traversable:
    """Path of a packaged lab data file.

    Parameters
    ----------
    name : str
        A key of :data:`LAB_FILES` (e.g. ``"glides"``), or a file name in
        ``frictionlib/data`` (e.g. ``"lab_truth.json"``).

    Returns
    -------
    importlib.resources.abc.Traversable
        Readable with ``.open()``; a real file path in ordinary installs.

    Raises
    ------
    ValueError
        If ``name`` is neither a known key nor a file of the data folder.
    """
    folder = resources.files("frictionlib") / "data"
    file_name = LAB_FILES.get(name, name)
    path = folder / file_name
    if not isinstance(name, str) or not path.is_file():
        known = ", ".join(sorted(LAB_FILES))
        raise ValueError(f"lab data {name!r}: not a packaged file; known names: {known} "
                         f"(or a file name in frictionlib/data, e.g. {TRUTH_FILE!r}). "
                         "Regenerate the files with "
                         "`python -m frictionlib.labdata --write-package-data`.")
    return path


def load_lab(name: str) -> pd.DataFrame:
    """Read one packaged lab CSV file into a DataFrame (SI units, see the data README).

    Parameters
    ----------
    name : str
        A key of :data:`LAB_FILES`.

    Returns
    -------
    pandas.DataFrame
    """
    if name not in LAB_FILES:
        raise ValueError(f"load_lab({name!r}): unknown lab file; allowed: "
                         f"{', '.join(sorted(LAB_FILES))}")
    with lab_data_path(name).open("r", encoding="utf-8") as fh:
        return pd.read_csv(fh, comment="#")


def load_glides() -> pd.DataFrame:
    """The 40 steady glides (20 voltages from 4 to 13.5 V, both directions).

    Columns: ``glide`` (index), ``direction`` (+1/−1), ``u`` applied voltage
    [V], ``v_ss`` measured steady velocity [m/s], ``F_ss = K u`` steady
    friction [N] (eq. 5.1 with ẍ = 0), ``K`` [N/V].
    """
    return load_lab("glides")


def load_velocity_step() -> pd.DataFrame:
    """The velocity step response (eqs. 5.9–5.13).

    Columns ``t`` [s], ``u`` [V], ``x_meas`` [m], ``v_meas`` [m/s].
    """
    return load_lab("velocity_step")


def load_open_loop(kind: str) -> pd.DataFrame:
    """One open-loop log of figs. 5.2–5.4.

    Parameters
    ----------
    kind : {"ramp", "decreasing", "sine"}
        u = 2t, u = 10/(1 + 2t) or u = 6 sin 2t [V].

    Returns
    -------
    pandas.DataFrame
        ``t`` [s], ``u`` [V], ``x_meas`` [m], ``v_meas`` [m/s].
    """
    if kind not in OPEN_LOOP_KINDS:
        raise ValueError(f"load_open_loop(kind={kind!r}): allowed kinds are "
                         f"{', '.join(OPEN_LOOP_KINDS)}")
    return load_lab(OPEN_LOOP_KINDS[kind])


def load_presliding() -> pd.DataFrame:
    """The presliding test of fig. 5.8: force ramped slowly to ±1.7 N.

    Columns ``t`` [s], ``u`` [V], ``force`` = K u [N], ``x_meas`` [m] and the
    simulation's ``x_true`` [m] (not measurable on the real cart; kept to show
    what the encoder misses).
    """
    return load_lab("presliding")


def load_lab_truth() -> dict[str, Any]:
    """The lab plant's true parameters (``lab_truth.json``) as a nested dict (SI units)."""
    with lab_data_path(TRUTH_FILE).open("r", encoding="utf-8") as fh:
        return json.load(fh)


def lab_record(name: str) -> Record:
    """One lab time series as a validated :class:`frictionlib.records.Record`.

    The position is the encoder's ``x_meas`` [m] with its count size, the
    input the applied voltage ``u`` [V] with K = 0.667 N/V (both from
    ``lab_truth.json``: a user of a real cart knows the encoder and the force
    constant, not the friction).

    Parameters
    ----------
    name : str
        A key of :data:`LAB_RECORDS` (``"ramp"``, ``"decreasing"``, ``"sine"``,
        ``"step"``, ``"presliding"``) or the file key it maps to.

    Returns
    -------
    records.Record

    Raises
    ------
    ValueError
        For an unknown name.

    Notes
    -----
    ``"presliding"`` (200 Hz) is a valid record whose encoder reading moves
    by a single count: the whole presliding motion lies below the
    resolution, and :func:`~frictionlib.identification.identify` says what
    such a record cannot determine.

    Examples
    --------
    >>> rec = lab_record("sine")
    >>> rec.n, rec.sample_rate, round(rec.resolution * 1e6, 2)      # samples, Hz, µm
    (6284, 1000.0, 45.38)
    """
    key = LAB_RECORDS.get(name, name)
    if key not in LAB_RECORDS.values():
        raise ValueError(f"lab_record({name!r}): allowed: {', '.join(LAB_RECORDS)}")
    truth = load_lab_truth()
    return Record.from_frame(load_lab(key), {"t": "t", "x": "x_meas", "u": "u"},
                             K=truth["cart"]["K"], resolution=truth["sensing"]["resolution"],
                             name=next(k for k, v in LAB_RECORDS.items() if v == key),
                             source=f"frictionlib/data/{LAB_FILES[key]}")


# ---------------------------------------------------------------------------------------
# EMPS
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class EmpsData:
    """One EMPS record (Janot, Gautier, Brunot 2019), as column vectors.

    Attributes
    ----------
    kind : str
        ``"estimation"`` or ``"validation"``.
    t : ndarray
        Time [s] (1 kHz).
    qm : ndarray
        Measured motor position on the load side [m].
    qg : ndarray
        Reference position [m].
    vir : ndarray
        Drive input [V].
    gtau : float
        Drive gain [N/V]; the drive force is ``gtau · vir``.
    kp : float
        Position-loop gain [1/s].
    kv : float
        Velocity-loop gain [V/(m/s)].
    pulses : ndarray or None
        The validation file's ``pulses_N`` [N] (None for the estimation file).
    source : str
        The file it was read from.
    """

    kind: str
    t: np.ndarray
    qm: np.ndarray
    qg: np.ndarray
    vir: np.ndarray
    gtau: float
    kp: float
    kv: float
    pulses: np.ndarray | None
    source: str

    @property
    def force(self) -> np.ndarray:
        """Drive force ``gtau · vir`` [N]."""
        return self.gtau * self.vir

    def to_record(self) -> Record:
        """This record as a :class:`frictionlib.records.Record` (closed loop).

        Position ``qm`` [m] with the encoder count :data:`EMPS_COUNT`, input
        ``vir`` [V] with K = ``gtau`` [N/V], reference ``qg`` [m].
        """
        return Record(t=self.t, x=self.qm, u=self.vir, K=self.gtau, x_ref=self.qg,
                      resolution=EMPS_COUNT, name=Path(self.source).name,
                      source=self.source, columns=(("t", "t"), ("x", "qm"), ("u", "vir"),
                                                   ("x_ref", "qg")))


def _repository_root():
    # The package folder's parent is the repository root for a source checkout or an
    # editable install; for a wheel install it is site-packages, where data/external
    # simply does not exist and the error message explains what to do.
    return Path(__file__).resolve().parent.parent


def emps_dir() -> Path:
    """The folder searched for the EMPS files.

    ``$FRICTIONLIB_EMPS_DIR`` if set, else ``<repo>/data/external/emps``.
    """
    env = os.environ.get(EMPS_ENV_VAR)
    if env:
        return Path(env).expanduser()
    return _repository_root() / "data" / "external" / "emps"


def _download_hint(folder, file_name):
    return (f"EMPS file {file_name!r} not found in {folder}. It belongs to the EMPS benchmark "
            "of the Nonlinear System Identification Benchmarks (Janot, Gautier, Brunot 2019, "
            "'Data Set and Reference Models of EMPS'); download the benchmark's data files "
            f"{EMPS_FILES['estimation']} and {EMPS_FILES['validation']} from the benchmark's "
            "site and put them in <repository>/data/external/emps/ (git-ignored), or set "
            f"${EMPS_ENV_VAR} to the folder that holds them.")


def load_emps(kind: str = "estimation") -> EmpsData:
    """Read one EMPS ``.mat`` file.

    Parameters
    ----------
    kind : {"estimation", "validation"}
        ``DATA_EMPS.mat`` (identification set) or ``DATA_EMPS_PULSES.mat``
        (validation set with added force pulses).

    Returns
    -------
    EmpsData

    Raises
    ------
    ValueError
        If ``kind`` is not one of the two allowed values.
    FileNotFoundError
        If the file is absent; the message says where to download the
        benchmark and where to put it.
    """
    if kind not in EMPS_FILES:
        raise ValueError(f"load_emps(kind={kind!r}): allowed kinds are 'estimation' "
                         "(DATA_EMPS.mat) and 'validation' (DATA_EMPS_PULSES.mat)")
    from scipy.io import loadmat  # imported here: only the EMPS path needs scipy.io

    folder = emps_dir()
    path = folder / EMPS_FILES[kind]
    if not path.is_file():
        raise FileNotFoundError(_download_hint(folder, EMPS_FILES[kind]))
    raw = loadmat(path)

    def column(name: str) -> np.ndarray:
        if name not in raw:
            raise ValueError(f"{path}: variable {name!r} missing; expected t, qm, qg, vir, "
                             "gtau, kp, kv (and pulses_N in the validation file)")
        return np.asarray(raw[name], dtype=float).ravel()

    def scalar(name: str) -> float:
        values = column(name)
        if values.size != 1:
            raise ValueError(f"{path}: {name!r} should be a scalar, has {values.size} values")
        return float(values[0])

    pulses = column("pulses_N") if "pulses_N" in raw else None
    return EmpsData(kind=kind, t=column("t"), qm=column("qm"), qg=column("qg"),
                    vir=column("vir"), gtau=scalar("gtau"), kp=scalar("kp"), kv=scalar("kv"),
                    pulses=pulses, source=str(path))


def load_emps_record(kind: str = "estimation") -> Record | None:
    """One EMPS file as an identification :class:`~frictionlib.records.Record`, or None.

    Like :func:`load_emps`, but a missing file gives ``None`` and prints where
    to get the benchmark (so that notebooks and studies run without it).

    Parameters
    ----------
    kind : {"estimation", "validation"}

    Returns
    -------
    records.Record or None
    """
    try:
        return load_emps(kind).to_record()
    except FileNotFoundError as exc:
        print(f"EMPS data not available.\n{exc}")
        return None


def load_emps_pair(skipped: str = "this section") -> tuple[EmpsData, EmpsData] | None:
    """Both EMPS files, ``(estimation, validation)``, or None if one is absent.

    Like :func:`load_emps_record`: a missing file gives ``None`` and prints
    ``"EMPS data not available — <skipped> is skipped."`` with where to get the
    benchmark, so that a notebook or study without it still runs.

    Parameters
    ----------
    skipped : str
        What the caller leaves out without the data (e.g. "this comparison").

    Returns
    -------
    tuple of EmpsData or None
    """
    try:
        return load_emps("estimation"), load_emps("validation")
    except FileNotFoundError as exc:
        print(f"EMPS data not available — {skipped} is skipped.\n{exc}")
        return None
