"""Inverse-dynamic-model least squares (IDIM-LS), the recipe published with the EMPS benchmark.

The model ``y = M q̈ + Fv q̇ + Fc sgn q̇ + offset`` is linear in its parameters, like the
thesis's eq. (5.8): zero-phase Butterworth filtering of the position, central differences,
parallel filtering and decimation, then ordinary least squares (Janot, Gautier, Brunot 2019).

- :func:`idim_regressor`, :func:`idim_ls` — the fit on one record (:class:`IdimFit`, whose
  :meth:`IdimFit.to_lugre` is the Coulomb + viscous model as a LuGre the simulator runs);
- :func:`idim_predict` — its force prediction on another record (:class:`IdimPrediction`);
- :func:`idim_records` — the fit on several :class:`~frictionlib.records.Record` at once
  (stage ii of :func:`~frictionlib.identification.identify`).

SI units throughout: s, m, m/s, m/s², N, kg, N·s/m, Hz.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import signal

from ..params import Cart, LuGre, validate_number
from ..records import Record
from ._numerics import as_1d, ols
from .step import bristle_damping

__all__ = ["IDIM_PARAMETERS", "IdimFit", "IdimPrediction", "idim_regressor", "idim_ls",
           "idim_predict", "IdimRecords", "idim_records"]



#: Parameter names of the IDIM models.
IDIM_PARAMETERS: dict[str, tuple[str, ...]] = {
    "symmetric": ("M", "Fv", "Fc", "offset"),
    "asymmetric": ("M", "Fv_pos", "Fv_neg", "Fc_pos", "Fc_neg"),
}


@dataclass(frozen=True)
class IdimFit:
    """Inverse-dynamic-model least squares ``y = Φ θ`` (EMPS README recipe).

    Model ``y = M q̈ + Fv q̇ + Fc sgn q̇ + offset`` (symmetric) or, with
    ``asymmetric=True``, ``M q̈ + Fv± q̇ + Fc+ [q̇>0] − Fc− [q̇<0]`` with
    separate coefficients for each direction. There is no offset in the
    asymmetric model: ``[q̇>0]`` and ``[q̇<0]`` add up to the offset's column
    of ones, so an offset would make Φ singular; it is absorbed,
    ``Fc+ = Fc + offset`` and ``Fc− = Fc − offset``.

    Attributes
    ----------
    names : tuple of str
        Parameter names: M [kg], Fv [N·s/m], Fc [N], offset [N] (or the
        asymmetric ones).
    theta : ndarray
        Estimates, in the order of ``names``.
    std : ndarray
        Standard deviations ``√diag(s² (ΦᵀΦ)⁻¹)``, ``s² = ‖r‖²/(N − p)``.
    relative_std : ndarray
        ``std/|θ|`` (fraction; ×100 for %).
    relative_residual : float
        ``‖y − Φ θ‖/‖y‖``.
    condition_number : float
        2-norm condition number of Φ (columns in SI units).
    n_samples : int
        Rows of Φ after edge removal and decimation.
    settings : dict
        cutoff_hz, order, decimation, edge, sample_rate, asymmetric.
    """

    names: tuple[str, ...]
    theta: np.ndarray
    std: np.ndarray
    relative_std: np.ndarray
    relative_residual: float
    condition_number: float
    n_samples: int
    settings: dict[str, Any]

    def as_dict(self) -> dict[str, float]:
        """``{name: estimate}``."""
        return dict(zip(self.names, (float(x) for x in self.theta)))

    def to_lugre(self, resolution: float) -> tuple[LuGre, Cart, float]:
        """The Coulomb + viscous model as a LuGre model the simulator can run.

        Coulomb friction ``F_C sgn q̇`` sticks at rest; LuGre with F_S = F_C (no
        Stribeck drop), σ2 = F_v and bristles so stiff that the whole presliding range
        F_C/σ0 is one encoder count, critically damped (σ1 by eqs. 5.14–5.15 with
        ξ = 1), is that model at the encoder's resolution.

        Parameters
        ----------
        resolution : float
            One encoder count [m], > 0 (the EMPS's: :data:`frictionlib.datasets.EMPS_COUNT`).

        Returns
        -------
        (LuGre, Cart, float)
            The friction, the cart (mass M [kg]; K = 1 N per input unit, as the fit's
            input is a force) and the offset force [N].

        Raises
        ------
        ValueError
            For an asymmetric fit, or a resolution that is not > 0 m.

        Examples
        --------
        >>> fit = IdimFit(names=IDIM_PARAMETERS["symmetric"], theta=np.array([95.0, 200.0,
        ...               20.0, -3.0]), std=np.ones(4), relative_std=np.ones(4),
        ...               relative_residual=0.04, condition_number=26.0, n_samples=100,
        ...               settings={})
        >>> friction, cart, offset = fit.to_lugre(5e-8)
        >>> friction.Fc / friction.sigma0, cart.m, offset          # one count [m], kg, N
        (5e-08, 95.0, -3.0)
        """
        th = self.as_dict()
        if set(th) != set(IDIM_PARAMETERS["symmetric"]):
            raise ValueError("IdimFit.to_lugre: needs the symmetric IDIM fit (M, Fv, Fc, offset)")
        resolution = validate_number("IdimFit.to_lugre", "resolution", resolution, low=0,
                                     low_open=True, allowed="one encoder count must be > 0 m")
        sigma0 = th["Fc"] / resolution
        sigma1 = bristle_damping(th["M"], sigma0, 1.0, th["Fv"]).sigma1
        friction = LuGre(sigma0=sigma0, sigma1=sigma1, sigma2=th["Fv"], Fc=th["Fc"],
                         Fs=th["Fc"], vs=0.01)
        return friction, Cart(m=th["M"], K=1.0, u_max=1e3), float(th["offset"])


@dataclass(frozen=True)
class IdimPrediction:
    """Force predicted by an :class:`IdimFit` on another record.

    Attributes
    ----------
    t : ndarray
        Times of the decimated samples [s].
    measured : ndarray
        Measured force, filtered and decimated like the regressor [N].
    predicted : ndarray
        ``Φ θ`` [N].
    relative_error : float
        ``‖measured − predicted‖/‖measured‖``.
    """

    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray
    relative_error: float


def _idim_settings(t: np.ndarray, cutoff_hz: float, order: int, decimation: int,
                   edge: int | None) -> tuple[float, float, int]:
    owner = "idim_ls"
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError(f"{owner}: t must be strictly increasing")
    fs = 1.0 / float(np.median(dt))
    if np.max(np.abs(dt * fs - 1.0)) > 0.01:
        raise ValueError(f"{owner}: the samples are not uniformly spaced (within 1 %); "
                         "resample first")
    cutoff_hz = validate_number(owner, "cutoff_hz", cutoff_hz, low=0, high=fs / 2, low_open=True,
                                high_open=True,
                                allowed=f"cut-off must lie in (0, {fs / 2:g}) Hz (Nyquist)")
    if isinstance(order, bool) or not isinstance(order, int) or not 1 <= order <= 12:
        raise ValueError(f"{owner}: order = {order!r}; the Butterworth order must be an "
                         "integer from 1 to 12")
    if isinstance(decimation, bool) or not isinstance(decimation, int) or decimation < 1:
        raise ValueError(f"{owner}: decimation = {decimation!r}; must be an integer >= 1")
    if edge is None:
        # Ten periods of the cut-off: the filtfilt start-up transient has decayed
        # by then for any order up to 12.
        edge = int(math.ceil(10 * fs / cutoff_hz))
    if isinstance(edge, bool) or not isinstance(edge, int) or edge < 0:
        raise ValueError(f"{owner}: edge = {edge!r}; must be an integer >= 0 samples")
    if t.size <= 2 * edge + 10 * decimation:
        raise ValueError(f"{owner}: {t.size} samples are too few for edge = {edge} and "
                         f"decimation = {decimation}")
    return fs, cutoff_hz, edge


def idim_regressor(q: Any, sample_rate: float, *, cutoff_hz: float = 100.0, order: int = 4,
                   asymmetric: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Filtered velocity, acceleration and the IDIM regressor Φ at the full rate.

    ``q`` is low-passed with a zero-phase Butterworth filter (forward and
    backward, ``scipy.signal.sosfiltfilt``), then differentiated twice by
    central differences (``numpy.gradient``).

    Parameters
    ----------
    q : array_like
        Measured position [m].
    sample_rate : float
        [Hz].
    cutoff_hz : float
        Butterworth cut-off [Hz].
    order : int
        Butterworth order (the forward-backward pass doubles it).
    asymmetric : bool
        Columns of the asymmetric model (see :class:`IdimFit`).

    Returns
    -------
    Phi : ndarray, shape (n, 4) or (n, 5)
    qd, qdd : ndarray
        Velocity [m/s] and acceleration [m/s²].
    """
    q = as_1d("q", q, "idim_regressor")
    sos = signal.butter(order, cutoff_hz, btype="low", fs=sample_rate, output="sos")
    qf = signal.sosfiltfilt(sos, q)
    dt = 1.0 / sample_rate
    qd = np.gradient(qf, dt)
    qdd = np.gradient(qd, dt)
    sgn = np.sign(qd)
    if asymmetric:
        pos, neg = (qd > 0).astype(float), (qd < 0).astype(float)
        Phi = np.column_stack([qdd, qd * pos, qd * neg, pos, -neg])
    else:
        Phi = np.column_stack([qdd, qd, sgn, np.ones_like(qd)])
    return Phi, qd, qdd


def _parallel_filter(columns: np.ndarray, decimation: int, edge: int) -> np.ndarray:
    """Drop the edges, then low-pass and decimate every column alike ("parallel filtering")."""
    trimmed = columns[edge:columns.shape[0] - edge] if edge else columns
    if decimation == 1:
        return trimmed
    # scipy's decimate: order-8 Chebyshev I at 0.8 × the new Nyquist, applied
    # forward and backward (zero phase) so the columns stay aligned with y.
    return signal.decimate(trimmed, decimation, ftype="iir", axis=0, zero_phase=True)


def idim_ls(t: Any, q: Any, force: Any, *, asymmetric: bool = False, cutoff_hz: float = 100.0,
            order: int = 4, decimation: int = 10, edge: int | None = None) -> IdimFit:
    """Inverse-dynamic-model least squares on a servo record (EMPS recipe).

    Steps (the EMPS benchmark's published recipe): zero-phase Butterworth low-pass
    of ``q``; central differences for q̇, q̈; drop ``edge`` samples at both
    ends (the filter's start-up); low-pass and decimate every column of Φ and
    the force alike (parallel filtering); solve ``y = Φ θ`` by least squares,
    the machinery of the thesis's eq. (5.8).

    Parameters
    ----------
    t : array_like
        Uniformly spaced times [s].
    q : array_like
        Measured position [m].
    force : array_like
        Measured actuator force [N] (EMPS: ``gtau · vir``).
    asymmetric : bool
        Separate (Fv, Fc) per direction (see :class:`IdimFit`).
    cutoff_hz : float
        Butterworth cut-off [Hz]; well above the closed-loop bandwidth.
    order : int
        Butterworth order.
    decimation : int
        Decimation factor of the parallel filter (1: none).
    edge : int, optional
        Samples dropped at each end before the parallel filter; default ten
        periods of the cut-off.

    Returns
    -------
    IdimFit
    """
    owner = "idim_ls"
    t = as_1d("t", t, owner)
    q = as_1d("q", q, owner)
    y = as_1d("force", force, owner)
    if not (t.shape == q.shape == y.shape):
        raise ValueError(f"{owner}: t, q and force must have the same length "
                         f"({t.size}, {q.size}, {y.size})")
    fs, cutoff_hz, edge = _idim_settings(t, cutoff_hz, order, decimation, edge)
    Phi, _, _ = idim_regressor(q, fs, cutoff_hz=cutoff_hz, order=order, asymmetric=asymmetric)
    filtered = _parallel_filter(np.column_stack([Phi, y]), decimation, edge)
    Phi_d, y_d = filtered[:, :-1], filtered[:, -1]
    theta, std, resid, _, cond, _ = ols(Phi_d, y_d)
    names = IDIM_PARAMETERS["asymmetric" if asymmetric else "symmetric"]
    with np.errstate(divide="ignore"):
        rel_std = std / np.abs(theta)
    settings = dict(cutoff_hz=cutoff_hz, order=order, decimation=decimation, edge=edge,
                    sample_rate=fs, asymmetric=bool(asymmetric))
    return IdimFit(names=names, theta=theta, std=std, relative_std=rel_std,
                   relative_residual=float(np.linalg.norm(resid) / np.linalg.norm(y_d)),
                   condition_number=cond, n_samples=int(y_d.size), settings=settings)


def idim_predict(fit: IdimFit, t: Any, q: Any, force: Any) -> IdimPrediction:
    """Predict the force of another record with an :class:`IdimFit` (direct validation).

    The record is processed exactly like the estimation data (same filter,
    edges and parallel decimation, from ``fit.settings``); the prediction
    ``Φ θ`` is compared with the measured force.

    Parameters
    ----------
    fit : IdimFit
    t, q, force : array_like
        Times [s], positions [m], measured force [N] of the validation record.

    Returns
    -------
    IdimPrediction
    """
    if not isinstance(fit, IdimFit):
        raise ValueError(f"idim_predict: fit = {fit!r} must be an IdimFit from idim_ls")
    owner = "idim_predict"
    t = as_1d("t", t, owner)
    q = as_1d("q", q, owner)
    y = as_1d("force", force, owner)
    if not (t.shape == q.shape == y.shape):
        raise ValueError(f"{owner}: t, q and force must have the same length")
    s = fit.settings
    fs, _, edge = _idim_settings(t, s["cutoff_hz"], s["order"], s["decimation"], s["edge"])
    Phi, _, _ = idim_regressor(q, fs, cutoff_hz=s["cutoff_hz"], order=s["order"],
                               asymmetric=s["asymmetric"])
    filtered = _parallel_filter(np.column_stack([Phi, y, t]), s["decimation"], edge)
    t_d = t[edge:t.size - edge][::s["decimation"]][:filtered.shape[0]]
    predicted = filtered[:, :-2] @ fit.theta
    measured = filtered[:, -2]
    return IdimPrediction(t=t_d, measured=measured, predicted=predicted,
                          relative_error=float(np.linalg.norm(measured - predicted)
                                               / np.linalg.norm(measured)))


@dataclass(frozen=True)
class IdimRecords:
    """IDIM least squares on several records at once (stage ii of ``identify``).

    Attributes
    ----------
    estimates, se : dict
        Parameter name (:data:`IDIM_PARAMETERS`) → estimate and standard error (SI).
    records : tuple of str
        Names of the records long enough to be used.
    condition_number : float
        Of the stacked regressor.
    """

    estimates: dict[str, float]
    se: dict[str, float]
    records: tuple[str, ...]
    condition_number: float


def idim_records(records: Sequence[Record], asymmetric: bool = False,
                 cutoff_hz: float = 100.0) -> IdimRecords | None:
    """IDIM least squares on every record at once (their rows stacked), or None if none fits.

    Each record is filtered at ``min(cutoff_hz, 0.4 × its rate)`` with edges of ten
    cut-off periods (at most an eighth of the record) and decimated by up to 10; a
    record too short for that is left out.

    Returns
    -------
    IdimRecords or None
        None when every record is too short.
    """
    blocks, ys, used = [], [], []
    for rec in records:
        fs = rec.sample_rate
        cut = min(cutoff_hz, 0.4 * fs)
        decimation = max(1, min(10, rec.n // 300))
        edge = min(int(math.ceil(10 * fs / cut)), rec.n // 8)
        try:
            _, cut, edge = _idim_settings(rec.t, cut, 4, decimation, edge)
        except ValueError:
            continue
        Phi, _, _ = idim_regressor(rec.x, fs, cutoff_hz=cut, order=4, asymmetric=asymmetric)
        filtered = _parallel_filter(np.column_stack([Phi, rec.drive_force]), decimation, edge)
        blocks.append(filtered[:, :-1])
        ys.append(filtered[:, -1])
        used.append(rec.name)
    if not blocks:
        return None
    A, y = np.vstack(blocks), np.concatenate(ys)
    theta, se, resid, _, cond, _ = ols(A, y)
    names = IDIM_PARAMETERS["asymmetric" if asymmetric else "symmetric"]
    return IdimRecords(estimates={n: float(v) for n, v in zip(names, theta)},
                       se={n: float(v) for n, v in zip(names, se)}, records=tuple(used),
                       condition_number=float(cond))
