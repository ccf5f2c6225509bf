"""A user's own log of a servo experiment: one validated record type for every file format.

:class:`Record` holds time [s], position [m] and the drive input (a voltage [V] with its
force constant K [N/V], or a force [N]), optionally the encoder's count [m] and, for a
closed-loop record, the reference position [m]. It is built from a
:class:`pandas.DataFrame`, a CSV, Parquet or MATLAB ``.mat`` file (:meth:`Record.load`
picks the reader by suffix) and validated on construction: a malformed log raises
``ValueError`` naming the column and the first bad row, and nothing is dropped, sorted or
resampled unless asked (:meth:`Record.segment`, :meth:`Record.resample`).

The record sits low in the layers (it needs only :mod:`frictionlib.params`), so that
:mod:`frictionlib.datasets` can hand out records of the packaged lab data and
:mod:`frictionlib.identification` can fit them.

SI units throughout: s, m, V, N, N/V.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
import pandas as pd

from .params import validate_number

__all__ = ["Record", "RECORD_ROLES", "MIN_RECORD_SAMPLES", "UNIFORM_TOLERANCE", "encoder_step",
           "STEP_TOLERANCE"]

#: The roles a record's columns can play, with their units.
RECORD_ROLES: dict[str, str] = {
    "t": "time [s], strictly increasing and uniformly spaced",
    "x": "position [m]",
    "counts": "position as encoder counts [-], with count_size [m]",
    "u": "drive input as a voltage [V], with K [N/V]",
    "force": "drive input as a force [N]",
    "x_ref": "reference position [m] (optional; closed-loop records)",
}

#: Fewest samples a record may have: identify fits up to 12 parameters and estimates the
#: residual correlation; below this the standard errors are not worth printing.
MIN_RECORD_SAMPLES: int = 50

#: Largest relative deviation of one time step from the median step (a uniform axis).
UNIFORM_TOLERANCE: float = 0.01

#: How close to a whole number of counts every position increment must be (as a fraction of
#: one count) for :func:`encoder_step` to call a position quantised: a CSV written with six
#: significant digits keeps increments within 10⁻⁴ of a count; noise of a tenth of a count
#: on every sample would not pass.
STEP_TOLERANCE: float = 0.02


def encoder_step(x: Any) -> float | None:
    """The encoder count a logged position steps by [m], read from its increments, or None.

    A quantised position changes only by whole counts, so every nonzero increment
    ``|x[k+1] − x[k]|`` is an integer multiple of one count. The count is the median of the
    smallest increments (those below 1.5 times the smallest), and it is accepted when
    every increment lies within :data:`STEP_TOLERANCE` counts of a whole number of them
    and at least ten increments are nonzero. A position that is not quantised (a simulated
    exact position, an interpolated or filtered log) gives None: there is no count to read.

    Parameters
    ----------
    x : array_like
        Positions [m].

    Returns
    -------
    float or None

    Examples
    --------
    >>> import numpy as np
    >>> x = 4.54e-5 * np.floor(np.linspace(0.0, 80.0, 500) ** 1.5 / 10)
    >>> round(encoder_step(x) * 1e6, 2)                   # µm
    45.4
    >>> encoder_step(np.sin(np.linspace(0.0, 3.0, 500))) is None
    True
    """
    d = np.abs(np.diff(np.asarray(x, dtype=float)))
    span = float(np.max(np.abs(x))) if d.size else 0.0
    # An increment below 10⁻⁹ of the span is floating-point noise of one level, not a step.
    d = d[d > 1e-9 * max(span, 1e-300)]
    if d.size < 10:
        return None
    smallest = d[d < 1.5 * d.min()]
    step = float(np.median(smallest))
    multiples = d / step
    if np.max(np.abs(multiples - np.round(multiples))) > STEP_TOLERANCE:
        return None
    return step


def _column_values(owner, role, source, values):
    """Float array of one column; non-numbers and NaN/inf are reported with their row."""
    raw = np.asarray(values).ravel()
    try:
        arr = raw.astype(float)
    except (TypeError, ValueError):
        arr = pd.to_numeric(pd.Series(raw), errors="coerce").to_numpy(dtype=float)
        bad = np.nonzero(~np.isfinite(arr))[0]
        i = int(bad[0])
        raise ValueError(f"{owner}: column {source!r} ({role}): row {i} is {raw[i]!r}, not a "
                         "number; nothing was dropped: fix the file or cut the record "
                         "explicitly (Record.segment)") from None
    bad = np.nonzero(~np.isfinite(arr))[0]
    if bad.size:
        i = int(bad[0])
        # In words, not as the float's repr: a reader meets this message in a table.
        what = ("a missing value (not a number)" if math.isnan(arr[i])
                else f"an infinite value ({'+' if arr[i] > 0 else '−'}∞)")
        count = "it is the only one" if bad.size == 1 else f"{bad.size} such rows in all"
        raise ValueError(f"{owner}: column {source!r} ({role}): row {i} is {what} ({count}); "
                         "nothing was dropped: fix the file or cut the record explicitly "
                         "(Record.segment)")
    return arr


def _check_time_axis(t: np.ndarray, name: str) -> None:
    """Strictly increasing and uniform (within :data:`UNIFORM_TOLERANCE`), or ValueError."""
    owner = "Record"
    dt = np.diff(t)
    bad = np.nonzero(dt <= 0)[0]
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(f"{owner}: column {name!r} (t): row {i} has t = {t[i]:.6g} s, "
                         f"not later than row {i - 1} ({t[i - 1]:.6g} s); the time axis "
                         "must be strictly increasing (nothing was sorted or dropped)")
    step = float(np.median(dt))
    off = np.nonzero(np.abs(dt / step - 1.0) > UNIFORM_TOLERANCE)[0]
    if off.size:
        i = int(off[0]) + 1
        raise ValueError(f"{owner}: column {name!r} (t): the step from row {i - 1} to "
                         f"row {i} is {dt[i - 1] * 1e3:.6g} ms, the median step is "
                         f"{step * 1e3:.6g} ms (more than {UNIFORM_TOLERANCE:.0%} apart): "
                         "the time axis is not uniform. Resample explicitly if that is "
                         "what you want (Record.from_frame(..., resample=rate) or "
                         "Record.resample)")


def _check_not_constant(clean: dict[str, np.ndarray], col: Any) -> None:
    """A constant position or input leaves nothing to identify: ValueError naming it."""
    for role in ("x", "u", "force"):
        if role in clean and np.all(clean[role] == clean[role][0]):
            what = ("the record shows no motion" if role == "x" else
                    "one input level cannot separate Coulomb from viscous friction or "
                    "the mass")
            raise ValueError(f"Record: column {col(role)!r} ({role}) is constant: every "
                             f"row equals row 0 ({clean[role][0]:.6g}); {what}, so there "
                             "is nothing to identify")


@dataclass(frozen=True)
class Record:
    """One logged experiment on a servo: time, position and drive input, validated.

    Build it with :meth:`from_frame`, :meth:`from_csv`, :meth:`from_parquet`,
    :meth:`from_mat` or :meth:`load` (by file suffix); the constructor itself
    takes arrays. Rows are numbered from 0 (the first data row after any
    header). Nothing is ever dropped, sorted or interpolated silently: a
    malformed record raises ``ValueError`` naming the column and the first
    bad row, and resampling happens only when asked (:meth:`resample`).

    Attributes
    ----------
    t : ndarray
        Time [s], strictly increasing, uniformly spaced (each step within
        :data:`UNIFORM_TOLERANCE` of the median).
    x : ndarray
        Position [m] (encoder counts are converted with ``resolution``).
    u : ndarray or None
        Drive input as a voltage [V]; the force is ``K u``.
    force : ndarray or None
        Drive input as a force [N] (instead of ``u``).
    K : float or None
        Force constant [N/V], required with ``u``.
    resolution : float or None
        Size of one encoder count [m], if the position is quantised.
    x_ref : ndarray or None
        Reference position [m] of a closed-loop record.
    name : str
        A label for tables.
    source : str
        Where it came from (file, columns).

    Raises
    ------
    ValueError
        If a column has non-finite values, the record has fewer than
        :data:`MIN_RECORD_SAMPLES` rows, the time axis is not strictly
        increasing or not uniform, the position or the input is constant, or
        the input is given both or neither as ``u`` and ``force``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(200) / 1000.0
    >>> rec = Record(t=t, x=0.5 * t**2, u=np.where(t > 0.05, 3.0, 0.0), K=0.667)
    >>> rec.sample_rate, rec.n, round(float(rec.drive_force.max()), 4)
    (1000.0, 200, 2.001)
    >>> Record(t=t[::-1], x=t, u=t, K=1.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: Record: column 't' (t): row 1 has t = 0.198 s, not later than row 0 (0.199 s)...
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray | None = None
    force: np.ndarray | None = None
    K: float | None = None
    resolution: float | None = None
    x_ref: np.ndarray | None = None
    name: str = "record"
    source: str = ""
    columns: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        owner = "Record"
        names = dict(self.columns) if self.columns else {}

        def col(role):
            return names.get(role, role)

        if (self.u is None) == (self.force is None):
            raise ValueError(f"{owner}: give the drive input either as a voltage u [V] (with K "
                             "[N/V]) or as a force [N], not both and not neither")
        arrays = {"t": self.t, "x": self.x, "u": self.u, "force": self.force,
                  "x_ref": self.x_ref}
        clean = {}
        for role, values in arrays.items():
            if values is None:
                continue
            clean[role] = _column_values(owner, col(role), col(role), values)
            object.__setattr__(self, role, clean[role])
        n = clean["t"].size
        for role, arr in clean.items():
            if arr.size != n:
                raise ValueError(f"{owner}: column {col(role)!r} ({role}) has {arr.size} rows "
                                 f"but {col('t')!r} has {n}; every column needs one value per "
                                 "row")
        if n < MIN_RECORD_SAMPLES:
            raise ValueError(f"{owner}: column {col('t')!r} (t) has {n} rows (rows 0–{n - 1}); "
                             f"at least {MIN_RECORD_SAMPLES} are needed to fit a model and "
                             "estimate its uncertainty")
        _check_time_axis(clean["t"], col("t"))
        _check_not_constant(clean, col)
        if self.u is not None:
            K = validate_number(owner, "K", self.K, allowed="the force constant in N/V is "
                                "required with a voltage input u, nonzero")
            if K == 0:
                raise ValueError(f"{owner}.K = 0: the force constant must be nonzero N/V")
            object.__setattr__(self, "K", K)
        elif self.K is not None:
            raise ValueError(f"{owner}: K = {self.K!r} given with a force input; K converts a "
                             "voltage u to force, leave it out")
        if self.resolution is not None:
            object.__setattr__(self, "resolution", validate_number(
                owner, "resolution", self.resolution, low=0, low_open=True,
                allowed="one encoder count must be > 0 m"))
        if not isinstance(self.name, str):
            raise ValueError(f"{owner}.name = {self.name!r}: must be a string")
        object.__setattr__(self, "columns", tuple(names.items()))

    # -- derived quantities -----------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def sample_rate(self) -> float:
        """Samples per second [Hz]: (n − 1)/(t[−1] − t[0]) (the axis is uniform)."""
        return float((self.t.size - 1) / (self.t[-1] - self.t[0]))

    @property
    def duration(self) -> float:
        """t[-1] − t[0] [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def drive_force(self) -> np.ndarray:
        """The drive force [N]: ``K u``, or the logged force."""
        if self.u is not None:
            return self.input_gain * self.u
        return cast(np.ndarray, self.force)

    @property
    def input(self) -> np.ndarray:
        """The input as logged: u [V] or force [N]."""
        return self.u if self.u is not None else cast(np.ndarray, self.force)

    @property
    def input_gain(self) -> float:
        """Force per unit of :attr:`input`: K [N/V] for a voltage, 1 for a force input."""
        # Validated together: K is given exactly when the input is a voltage.
        return self.K if self.K is not None else 1.0

    @property
    def closed_loop(self) -> bool:
        """True when the record has a reference position ``x_ref``."""
        return self.x_ref is not None

    def __repr__(self) -> str:
        kind = f"u [V], K = {self.K:g} N/V" if self.u is not None else "force [N]"
        res = "" if self.resolution is None else f", count {self.resolution * 1e6:.4g} µm"
        return (f"Record({self.name!r}: {self.n} samples at {self.sample_rate:g} Hz over "
                f"{self.duration:g} s, {kind}{res})")

    # -- explicit transformations -----------------------------------------------------------
    def with_resolution(self, resolution: float | None) -> Record:
        """The same record with its encoder count [m] set (e.g. :func:`encoder_step`'s).

        Examples
        --------
        >>> import numpy as np
        >>> t = np.arange(200) / 1000.0
        >>> rec = Record(t=t, x=1e-5 * np.floor(1e4 * t**2), u=t, K=1.0)
        >>> rec.with_resolution(encoder_step(rec.x)).resolution
        1e-05
        """
        return self._replace(resolution=resolution)

    def _replace(self, **changes: Any) -> Record:
        values = {f: getattr(self, f) for f in ("t", "x", "u", "force", "K", "resolution",
                                                 "x_ref", "name", "source", "columns")}
        values.update(changes)
        return Record(**values)

    def segment(self, t_start: float | None = None,
                t_stop: float | None = None) -> Record:
        """The rows with ``t_start ≤ t ≤ t_stop`` [s] as a new record (an explicit cut).

        Examples
        --------
        >>> import numpy as np
        >>> t = np.arange(1000) / 1000.0
        >>> rec = Record(t=t, x=t**2, force=np.sin(t), name="demo")
        >>> rec.segment(0.2, 0.5).n
        301
        """
        lo = -math.inf if t_start is None else float(t_start)
        hi = math.inf if t_stop is None else float(t_stop)
        keep = (self.t >= lo - 1e-12) & (self.t <= hi + 1e-12)
        def cut(a):
            return None if a is None else a[keep]
        return self._replace(t=self.t[keep], x=self.x[keep], u=cut(self.u),
                             force=cut(self.force), x_ref=cut(self.x_ref),
                             source=f"{self.source} [t from {lo:g} to {hi:g} s]")

    def resample(self, rate: float) -> Record:
        """The record on a uniform grid of ``rate`` [Hz] (explicit; the original is unchanged).

        Position and reference are interpolated linearly; the input is held
        (zero-order hold: the value logged at or before each new time), as a
        drive holds its input between samples.

        Examples
        --------
        >>> import numpy as np
        >>> t = np.arange(1000) / 1000.0
        >>> Record(t=t, x=t**2, force=np.sin(t)).resample(250.0).n
        250
        """
        rate = validate_number("Record.resample", "rate", rate, low=0, low_open=True,
                               allowed="the new sample rate must be > 0 Hz")
        return self._replace(**_resampled(self.t, {"x": self.x, "u": self.u,
                                                   "force": self.force, "x_ref": self.x_ref},
                                          rate),
                             source=f"{self.source} [resampled to {rate:g} Hz]")

    # -- constructors -----------------------------------------------------------------------
    @classmethod
    def from_frame(cls, frame: pd.DataFrame | Mapping[str, Any],
                   columns: Mapping[str, str] | None = None, *, K: float | None = None,
                   count_size: float | None = None, resolution: float | None = None,
                   resample: float | None = None, name: str = "record",
                   source: str = "DataFrame") -> Record:
        """A record from a :class:`pandas.DataFrame` (or a dict of columns).

        Parameters
        ----------
        frame : pandas.DataFrame or mapping
            The logged columns.
        columns : mapping, optional
            Role → column name, roles of :data:`RECORD_ROLES`: ``t`` and ``x``
            (or ``counts``) and ``u`` (or ``force``), optionally ``x_ref``.
            Default: the roles' own names, with ``x_meas`` accepted for ``x``.
        K : float, optional
            Force constant [N/V] for a voltage input.
        count_size : float, optional
            One encoder count [m]; required with ``counts`` (x = counts ·
            count_size), and then also the record's resolution.
        resolution : float, optional
            One encoder count [m] when ``x`` is already in metres.
        resample : float, optional
            Resample to this rate [Hz] before validating (explicit; see
            :meth:`resample`).
        name, source : str
            Labels.

        Returns
        -------
        Record

        Raises
        ------
        ValueError
            For a missing column (the message lists the frame's columns), an
            unknown role, and every check of :class:`Record`.

        Examples
        --------
        >>> import pandas as pd
        >>> df = pd.DataFrame({"time": [0.0, 0.001, 0.002], "enc": [0, 1, 3], "V": [1, 2, 2]})
        >>> Record.from_frame(df, {"t": "time", "counts": "enc", "u": "V"}, K=0.667,
        ...                   count_size=4.5e-5)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: Record: column 'time' (t) has 3 rows (rows 0–2); at least 50 are needed...
        >>> Record.from_frame(df, {"t": "time", "x": "pos", "u": "V"},
        ...                   K=0.667)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: Record: column 'pos' for x (position [m]) is missing; the data have columns...
        """
        owner = "Record"
        if isinstance(frame, dict):
            frame = pd.DataFrame(frame)
        if not isinstance(frame, pd.DataFrame):
            raise ValueError(f"{owner}.from_frame: frame must be a pandas DataFrame or a dict "
                             f"of columns, got {type(frame).__name__}")
        if columns is None:
            columns = {r: r for r in RECORD_ROLES if r in frame.columns}
            if "x" not in columns and "counts" not in columns and "x_meas" in frame.columns:
                columns["x"] = "x_meas"
        columns = dict(columns)
        unknown = [r for r in columns if r not in RECORD_ROLES]
        if unknown:
            raise ValueError(f"{owner}: unknown role(s) {', '.join(map(repr, unknown))}; "
                             f"allowed: {', '.join(RECORD_ROLES)}")
        needed = [("t",), ("x", "counts"), ("u", "force")]
        for group in needed:
            present = [r for r in group if r in columns]
            if len(present) != 1:
                what = " or ".join(f"{r} ({RECORD_ROLES[r]})" for r in group)
                raise ValueError(f"{owner}: columns must name exactly one of {what}; got "
                                 f"{present or 'none'}")
        have = ", ".join(repr(str(c)) for c in frame.columns)
        for role, name_ in columns.items():
            if name_ not in frame.columns:
                raise ValueError(f"{owner}: column {name_!r} for {role} ({RECORD_ROLES[role]}) "
                                 f"is missing; the data have columns {have}. Name the columns "
                                 "with columns={'t': ..., 'x': ..., 'u': ...}")
        data = {role: _column_values(owner, role, name_, frame[name_].to_numpy())
                for role, name_ in columns.items()}
        if "counts" in data:
            size = validate_number(owner, "count_size", count_size, low=0, low_open=True,
                                   allowed="positions given as counts need the size of one "
                                   "count in m (count_size)")
            data["x"] = data.pop("counts") * size
            resolution = size if resolution is None else resolution
        elif count_size is not None:
            raise ValueError(f"{owner}: count_size = {count_size!r} given but the position is "
                             "in metres (role x); use resolution= for its encoder count, or "
                             "the role counts")
        if resample is not None:
            rate = validate_number(owner, "resample", resample, low=0, low_open=True,
                                   allowed="the new sample rate must be > 0 Hz")
            t = data.pop("t")
            if np.any(np.diff(t) <= 0):
                i = int(np.nonzero(np.diff(t) <= 0)[0][0]) + 1
                raise ValueError(f"{owner}: column {columns['t']!r} (t): row {i} is not later "
                                 f"than row {i - 1}; resampling needs an increasing time axis")
            data.update(_resampled(t, {k: data.get(k) for k in ("x", "u", "force", "x_ref")},
                                   rate))
            source = f"{source} [resampled to {rate:g} Hz]"
        roles = dict(columns)
        if "counts" in roles:
            roles["x"] = roles.pop("counts")
        return cls(t=data["t"], x=data["x"], u=data.get("u"), force=data.get("force"), K=K,
                   resolution=resolution, x_ref=data.get("x_ref"), name=name, source=source,
                   columns=tuple(roles.items()))

    @classmethod
    def from_csv(cls, path: str | Path, columns: Mapping[str, str] | None = None,
                 **kwargs: Any) -> Record:
        """A record from a CSV file (lines starting with ``#`` are comments).

        Parameters as :meth:`from_frame` (``path`` instead of ``frame``).

        Examples
        --------
        >>> from frictionlib import datasets
        >>> rec = Record.from_csv(datasets.lab_data_path("open_loop_ramp"),
        ...                       {"t": "t", "x": "x_meas", "u": "u"}, K=0.667)
        >>> rec.n, rec.sample_rate
        (3001, 1000.0)
        """
        path = existing_file(path, "CSV")
        try:
            frame = pd.read_csv(path, comment="#")
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
            raise ValueError(f"Record.from_csv: {path} is not a readable CSV file ({exc})") \
                from None
        kwargs.setdefault("name", Path(str(path)).stem)
        kwargs.setdefault("source", str(path))
        return cls.from_frame(frame, columns, **kwargs)

    @classmethod
    def from_parquet(cls, path: str | Path, columns: Mapping[str, str] | None = None,
                     **kwargs: Any) -> Record:
        """A record from a Parquet file (needs the optional package ``pyarrow``).

        Parquet is optional: reading it needs pyarrow (about 40 MB), which the
        project does not pin because CSV and ``.mat`` cover its own data; the
        error says how to install it. Parameters as :meth:`from_frame`.

        Raises
        ------
        ImportError
            If neither pyarrow nor fastparquet is installed.
        """
        path = existing_file(path, "Parquet")
        if not any(importlib.util.find_spec(m) is not None for m in ("pyarrow", "fastparquet")):
            raise ImportError("Record.from_parquet: reading Parquet needs the optional package "
                              "pyarrow (`python -m pip install pyarrow`, or the extra "
                              "frictionlib[parquet]; about 40 MB) or fastparquet; or save the "
                              "record as CSV or .mat, which need nothing extra")
        frame = pd.read_parquet(path)
        kwargs.setdefault("name", Path(str(path)).stem)
        kwargs.setdefault("source", str(path))
        return cls.from_frame(frame, columns, **kwargs)

    @classmethod
    def from_mat(cls, path: str | Path, columns: Mapping[str, str] | None = None, *,
                 K: float | str | None = None, **kwargs: Any) -> Record:
        """A record from a MATLAB ``.mat`` file (``scipy.io.loadmat``; vectors are columns).

        Parameters as :meth:`from_frame`; ``K`` may also be the name of a
        scalar variable of the file (e.g. ``K="gtau"`` for EMPS).

        Examples
        --------
        >>> import numpy as np, scipy.io, tempfile, os
        >>> t = np.arange(100) / 1000.0
        >>> path = os.path.join(tempfile.mkdtemp(), "demo.mat")
        >>> scipy.io.savemat(path, {"t": t, "q": t**2, "F": np.cos(t), "g": 2.0})
        >>> Record.from_mat(path, {"t": "t", "x": "q", "u": "F"}, K="g").K
        2.0
        """
        from scipy.io import loadmat
        from scipy.io.matlab import MatReadError

        path = existing_file(path, ".mat")
        try:
            raw = loadmat(path)
        except (MatReadError, ValueError, OSError, TypeError, NotImplementedError) as exc:
            raise ValueError(f"Record.from_mat: {path} is not a readable .mat file ({exc})") \
                from None
        variables = {k: np.asarray(v) for k, v in raw.items() if not k.startswith("__")}
        if isinstance(K, str):
            if K not in variables or variables[K].size != 1:
                raise ValueError(f"Record.from_mat: K = {K!r} must name a scalar variable of "
                                 f"{path}; it has {', '.join(sorted(variables))}")
            K = float(np.asarray(variables[K], dtype=float).ravel()[0])
        wanted = set((columns or {}).values())
        vectors = {k: v.ravel() for k, v in variables.items()
                   if v.size > 1 and (not wanted or k in wanted)}
        if len({v.size for v in vectors.values()}) > 1:
            sizes = ", ".join(f"{k}: {v.size}" for k, v in vectors.items())
            raise ValueError(f"Record.from_mat: the variables have different lengths ({sizes}); "
                             "a record needs one value per row in every column")
        frame = pd.DataFrame(vectors)
        kwargs.setdefault("name", Path(str(path)).stem)
        kwargs.setdefault("source", str(path))
        return cls.from_frame(frame, columns, K=K, **kwargs)

    @classmethod
    def load(cls, path: str | Path, columns: Mapping[str, str] | None = None,
             **kwargs: Any) -> Record:
        """A record from a file, by its suffix: ``.csv``/``.txt``, ``.parquet``/``.pq``, ``.mat``.

        Parameters as :meth:`from_frame`.

        Raises
        ------
        FileNotFoundError
            If the file does not exist.
        ValueError
            For an unknown suffix and every check of :meth:`from_frame`.
        """
        suffix = Path(str(path)).suffix.lower()
        readers = {".csv": cls.from_csv, ".txt": cls.from_csv, ".parquet": cls.from_parquet,
                   ".pq": cls.from_parquet, ".mat": cls.from_mat}
        if suffix not in readers:
            raise ValueError(f"Record.load: {path}: unknown file type {suffix or '(none)'!r}; "
                             "allowed: .csv, .txt, .parquet, .pq, .mat")
        return readers[suffix](path, columns, **kwargs)


def existing_file(path: Any, kind: str) -> Any:
    """``path`` as a readable file (a Path or a package resource), or FileNotFoundError."""
    p = path if callable(getattr(path, "is_file", None)) else Path(str(path))
    if not p.is_file():
        raise FileNotFoundError(f"Record: {kind} file {str(path)!r} not found")
    return p


def _resampled(t, arrays, rate):
    """Arrays on the uniform grid t0 + k/rate: linear for x, x_ref; zero-order hold for inputs."""
    n = int(math.floor((t[-1] - t[0]) * rate + 1e-9)) + 1
    grid = t[0] + np.arange(n) / rate
    out = {"t": grid}
    for role, values in arrays.items():
        if values is None:
            out[role] = None
        elif role in ("u", "force"):
            idx = np.clip(np.searchsorted(t, grid + 1e-12 / rate, side="right") - 1, 0,
                          t.size - 1)
            out[role] = np.asarray(values)[idx]
        else:
            out[role] = np.interp(grid, t, values)
    return out

