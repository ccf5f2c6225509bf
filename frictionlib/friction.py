"""Friction models of thesis ch. 2 and 4, vectorised over numpy arrays.

Static maps (Coulomb, viscous, static + Coulomb + viscous, exponential
Stribeck), the Dahl model and the LuGre model of eqs. (4.1)–(4.3) with the
steady-state curve (5.2) in its corrected form (ERRATA E1). All velocities in
m/s, forces in N, deflections in m.
"""

from __future__ import annotations

import math
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from .params import FRICTION_MODELS, GMS, DirectionalLuGre, ElastoPlastic, LuGre

#: Any of the friction models of :data:`frictionlib.params.FRICTION_MODELS` (for type hints).
FrictionModel: TypeAlias = LuGre | DirectionalLuGre | ElastoPlastic | GMS

__all__ = [
    "coulomb", "viscous", "static_coulomb_viscous", "stribeck",
    "dahl_zdot", "dahl_force",
    "lugre_g", "lugre_p", "lugre_z_ss", "lugre_zdot", "lugre_force", "steady_state_friction",
    "ep_alpha", "ep_zdot", "ep_force",
    "gms_threshold", "gms_slipping", "gms_zdot", "gms_force",
    "friction_force", "recorded_deflection", "initial_deflection", "advance_deflection",
    "dahl_model", "bristle_segments", "dissipation_margin", "passivity_bounds",
]


def _sign(v):
    return np.sign(np.asarray(v, dtype=float))


def coulomb(v: ArrayLike, Fc: float) -> np.ndarray:
    """Coulomb friction ``Fc sgn(v)`` [N] (zero at v = 0).

    Parameters
    ----------
    v : array_like
        Sliding velocity [m/s].
    Fc : float
        Coulomb level [N].

    Examples
    --------
    >>> coulomb([-0.1, 0.0, 0.1], 2.0).tolist()
    [-2.0, 0.0, 2.0]
    """
    return Fc * _sign(v)


def viscous(v: ArrayLike, sigma2: float) -> np.ndarray:
    """Viscous friction ``σ2 v`` [N] for velocity ``v`` [m/s] and ``σ2`` [N·s/m]."""
    return sigma2 * np.asarray(v, dtype=float)


def static_coulomb_viscous(v: ArrayLike, Fc: float, Fs: float, sigma2: float,
                           applied_force: ArrayLike = 0.0) -> np.ndarray:
    """Classical static + Coulomb + viscous friction (thesis ch. 2) [N].

    While sliding (v ≠ 0): ``Fc sgn(v) + σ2 v``. At rest the friction balances
    the applied force up to the static level: ``clip(applied_force, −Fs, Fs)``.

    Parameters
    ----------
    v : array_like
        Velocity [m/s].
    Fc, Fs : float
        Coulomb and static levels [N], Fs ≥ Fc.
    sigma2 : float
        Viscous coefficient [N·s/m].
    applied_force : array_like
        External force acting at rest [N].

    Examples
    --------
    At rest friction balances 1 N, but not 5 N (> F_S); sliding at 0.1 m/s it is 2 + 0.46 N:

    >>> static_coulomb_viscous([0.0, 0.0, 0.1], 2.0, 2.15, 4.6,
    ...                        applied_force=[1.0, 5.0, 0.0]).tolist()
    [1.0, 2.15, 2.46]
    """
    v = np.asarray(v, dtype=float)
    sliding = Fc * _sign(v) + sigma2 * v
    sticking = np.clip(applied_force, -Fs, Fs)
    return np.where(v != 0.0, sliding, sticking)


def stribeck(v: ArrayLike, Fc: float, Fs: float, vs: float, sigma2: float = 0.0,
             delta: float = 2.0) -> np.ndarray:
    """Exponential Stribeck curve ``(Fc + (Fs − Fc) e^{−|v/vs|^δ}) sgn(v) + σ2 v`` [N].

    With δ = 2 this is the steady state of the LuGre model, eqs. (4.3) and
    (5.2) with the sign misprint of (5.2) corrected (ERRATA E1).

    Parameters
    ----------
    v : array_like
        Velocity [m/s].
    Fc, Fs : float
        Coulomb and static levels [N].
    vs : float
        Stribeck velocity [m/s].
    sigma2 : float
        Viscous coefficient [N·s/m].
    delta : float
        Stribeck exponent δ.

    Examples
    --------
    From near F_S at 1 mm/s down to F_C well above v_s = 5 mm/s (the §5.4 levels, σ2 = 0):

    >>> [round(F, 4) for F in stribeck([0.001, 0.005, 0.1], 2.0, 2.15, 0.005).tolist()]
    [2.1441, 2.0552, 2.0]
    """
    v = np.asarray(v, dtype=float)
    level = Fc + (Fs - Fc) * np.exp(-np.abs(v / vs) ** delta)
    return level * _sign(v) + sigma2 * v


def dahl_zdot(z: float | np.ndarray, v: float | np.ndarray, sigma0: float, Fc: float) -> np.ndarray:
    """Dahl model (ch. 2): ``dz/dt = v − σ0 |v| z / Fc`` [m/s], friction σ0 z."""
    return v - sigma0 * np.abs(v) * z / Fc


def dahl_force(z: ArrayLike, sigma0: float) -> np.ndarray:
    """Dahl friction force ``σ0 z`` [N] for deflection ``z`` [m]."""
    return sigma0 * np.asarray(z, dtype=float)


def _params_for(model, v):
    """Per-sample (Fc, Fs, vs, σ2, δ) of the steady-state curve of any friction model."""
    if isinstance(model, (LuGre, ElastoPlastic, GMS)):
        return model.Fc, model.Fs, model.vs, model.sigma2, model.delta
    if isinstance(model, DirectionalLuGre):
        pos = np.asarray(v, dtype=float) >= 0
        pick = [np.where(pos, getattr(model.positive, n), getattr(model.negative, n))
                for n in ("Fc", "Fs", "vs", "sigma2", "delta")]
        return tuple(pick)
    raise ValueError(f"friction model {model!r}: expected one of "
                     f"{', '.join(k.__name__ for k in FRICTION_MODELS)}")


def lugre_g(model: LuGre | DirectionalLuGre | ElastoPlastic, v: ArrayLike) -> np.ndarray:
    """The Stribeck function g(v) of eq. (4.3) [m]: ``σ0 g = Fc + (Fs−Fc) e^{−|v/vs|^δ}``.

    Examples
    --------
    F_S/σ0 at rest, F_C/σ0 when sliding fast, in µm:

    >>> [round(g * 1e6, 2) for g in lugre_g(LuGre(), [0.0, 1.0]).tolist()]
    [21.5, 20.0]
    """
    v = np.asarray(v, dtype=float)
    Fc, Fs, vs, _, delta = _params_for(model, v)
    return (Fc + (Fs - Fc) * np.exp(-np.abs(v / vs) ** delta)) / model.sigma0


def lugre_p(model: LuGre | DirectionalLuGre | ElastoPlastic, v: ArrayLike) -> np.ndarray:
    """The rate ``p(v) = |v|/g(v)`` of eq. (7.24) [1/s]."""
    v = np.asarray(v, dtype=float)
    return np.abs(v) / lugre_g(model, v)


def lugre_z_ss(model: LuGre | DirectionalLuGre | ElastoPlastic, v: ArrayLike) -> np.ndarray:
    """Steady-state deflection ``z_ss = g(v) sgn(v)`` [m] (ch. 4).

    Examples
    --------
    >>> [round(z * 1e6, 2) for z in lugre_z_ss(LuGre(), [-1.0, 1.0]).tolist()]   # µm
    [-20.0, 20.0]
    """
    return lugre_g(model, v) * _sign(v)


def lugre_zdot(model: LuGre | DirectionalLuGre | ElastoPlastic, z: ArrayLike,
               v: ArrayLike) -> np.ndarray:
    """Bristle dynamics, eq. (4.1): ``dz/dt = v − p(v) z`` [m/s]."""
    return np.asarray(v, dtype=float) - lugre_p(model, v) * np.asarray(z, dtype=float)


def lugre_force(model: LuGre | DirectionalLuGre | ElastoPlastic, z: ArrayLike,
                v: ArrayLike) -> np.ndarray:
    """Friction force, eq. (4.2): ``F = σ0 z + σ1 dz/dt + σ2 v`` [N].

    Examples
    --------
    With the bristles at their steady state the force is the steady-state curve (5.2):

    >>> model, v = LuGre(), 0.05
    >>> round(float(lugre_force(model, lugre_z_ss(model, v), v)), 4)
    2.23
    >>> round(float(steady_state_friction(model, v)), 4)
    2.23
    """
    v = np.asarray(v, dtype=float)
    _, _, _, sigma2, _ = _params_for(model, v)
    return model.sigma0 * np.asarray(z, dtype=float) + model.sigma1 * lugre_zdot(model, z, v) \
        + sigma2 * v


def steady_state_friction(model: FrictionModel, v: ArrayLike) -> np.ndarray:
    """Steady-state friction at constant velocity, eq. (5.2) with ERRATA E1 [N].

    ``F_ss = (Fc + (Fs − Fc) e^{−(v/vs)²}) sgn(v) + σ2 v``: at v → 0⁺ it tends
    to Fs (2.15 N with the §5.4 values), not to the printed Fs + 2 Fc. The
    same curve is the steady state of :class:`~frictionlib.params.ElastoPlastic`
    and :class:`~frictionlib.params.GMS` (with their δ).

    Examples
    --------
    >>> round(float(steady_state_friction(LuGre(), 1e-9)), 6)   # F_S, not F_S + 2 F_C
    2.15
    """
    v = np.asarray(v, dtype=float)
    Fc, Fs, vs, sigma2, delta = _params_for(model, v)
    return stribeck(v, Fc, Fs, vs, sigma2, delta)



# -- after LuGre: elasto-plastic (Dupont et al. 2002) ----------------------------------------

def ep_alpha(model: ElastoPlastic, z: ArrayLike, v: ArrayLike) -> np.ndarray:
    """The elasto-plastic weight α(z, v) ∈ [0, 1] of Dupont et al. (IEEE TAC 47(5), 2002).

    0 while |z| ≤ z_ba or z v ≤ 0 (elastic: the bristles only bend);
    ``½ + ½ sin(π (|z| − (z_max + z_ba)/2)/(z_max − z_ba))`` for
    z_ba < |z| < z_max = g(v) (the partly plastic transition); 1 for |z| ≥ z_max.

    Parameters
    ----------
    model : ElastoPlastic
    z : array_like
        Deflection [m].
    v : array_like
        Velocity [m/s].

    Examples
    --------
    >>> from frictionlib.params import ElastoPlastic
    >>> ep = ElastoPlastic()                              # z_ba = 10 µm, g(0) = 21.5 µm
    >>> [float(ep_alpha(ep, z, 1e-4)) for z in (5e-6, 3e-5, -3e-5)]
    [0.0, 1.0, 0.0]
    """
    _require(model, ElastoPlastic, "ep_alpha")
    z = np.asarray(z, dtype=float)
    v = np.asarray(v, dtype=float)
    z_max = lugre_g(model, v)
    a = np.abs(z)
    z_ba = model.z_ba
    ramp = 0.5 + 0.5 * np.sin(np.pi * (a - 0.5 * (z_max + z_ba)) / (z_max - z_ba))
    alpha = np.where(a <= z_ba, 0.0, np.where(a >= z_max, 1.0, ramp))
    return np.where(z * v > 0.0, alpha, 0.0)


def ep_zdot(model: ElastoPlastic, z: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Elasto-plastic deflection rate ``dz/dt = v (1 − α z/z_ss) = v − α(z, v) p(v) z`` [m/s].

    Examples
    --------
    >>> from frictionlib.params import ElastoPlastic
    >>> float(ep_zdot(ElastoPlastic(), 5e-6, 1e-3))       # inside the stiction region: dz/dt = v
    0.001
    """
    _require(model, ElastoPlastic, "ep_zdot")
    z = np.asarray(z, dtype=float)
    v = np.asarray(v, dtype=float)
    return v - ep_alpha(model, z, v) * lugre_p(model, v) * z


def ep_force(model: ElastoPlastic, z: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Elasto-plastic friction ``F = σ0 z + σ1 dz/dt + σ2 v`` [N] (as eq. 4.2).

    Examples
    --------
    >>> from frictionlib.params import ElastoPlastic
    >>> round(float(ep_force(ElastoPlastic(), 5e-6, 0.0)), 9)   # σ0 z at rest
    0.5
    """
    _require(model, ElastoPlastic, "ep_force")
    v = np.asarray(v, dtype=float)
    return model.sigma0 * np.asarray(z, dtype=float) + model.sigma1 * ep_zdot(model, z, v) \
        + model.sigma2 * v


# -- after LuGre: Generalized Maxwell-Slip (Al-Bender et al. 2005) ---------------------------

#: A block counts as slipping once k_i |z_i| ≥ α_i s(v) (1 − this): a block put on its
#: threshold by the return mapping stays there up to rounding.
GMS_SLIP_TOLERANCE = 1e-9


def gms_threshold(model: GMS, v: ArrayLike) -> np.ndarray:
    """The Stribeck curve s(v) = Fc + (Fs − Fc) e^{−|v/vs|^δ} [N]; block i slips at α_i s(v).

    Examples
    --------
    >>> from frictionlib.params import GMS
    >>> float(gms_threshold(GMS(), 0.0)), round(float(gms_threshold(GMS(), 1.0)), 12)
    (2.15, 2.0)
    """
    _require(model, GMS, "gms_threshold")
    v = np.asarray(v, dtype=float)
    return model.Fc + (model.Fs - model.Fc) * np.exp(-np.abs(v / model.vs) ** model.delta)


def _gms_arrays(model: GMS, z: ArrayLike, v: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    z = np.asarray(z, dtype=float)
    if z.shape[-1:] != (model.n_blocks,):
        raise ValueError(f"GMS: z has shape {z.shape}; its last axis must hold the "
                         f"{model.n_blocks} block deflections [m]")
    v = np.asarray(v, dtype=float)
    return z, v[..., None]


def gms_slipping(model: GMS, z: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Which blocks slip: z_i v > 0 and k_i |z_i| ≥ α_i s(v) (boolean, shape of z).

    Parameters
    ----------
    model : GMS
    z : array_like, shape (..., N)
        Block deflections [m].
    v : array_like, shape (...)
        Velocity [m/s].

    Examples
    --------
    >>> from frictionlib.params import GMS
    >>> g = GMS(stiffness=(1e4, 1e4), alpha=(0.5, 0.5), Fc=1.0, Fs=1.0)
    >>> gms_slipping(g, [5e-5, 2e-5], 1e-3).tolist()      # thresholds 0.5 N = k · 50 µm
    [True, False]
    """
    _require(model, GMS, "gms_slipping")
    z, v = _gms_arrays(model, z, v)
    k = np.asarray(model.stiffness)
    limit = np.asarray(model.alpha) * gms_threshold(model, v) * (1.0 - GMS_SLIP_TOLERANCE)
    return (z * v > 0.0) & (k * np.abs(z) >= limit)


def gms_zdot(model: GMS, z: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Block deflection rates [m/s], shape of z.

    Sticking: dz_i/dt = v. Slipping: k_i dz_i/dt = C (α_i sgn(v) − k_i z_i/s(v)),
    the slip law of Al-Bender, Lampaert and Swevers (IEEE TAC 50(11), 2005).

    Examples
    --------
    >>> from frictionlib.params import GMS
    >>> g = GMS(stiffness=(1e4, 1e4), alpha=(0.5, 0.5), Fc=1.0, Fs=1.0)
    >>> gms_zdot(g, [5e-5, 2e-5], 1e-3).tolist()          # on its threshold: at rest; sticking: v
    [0.0, 0.001]
    """
    z, v = _gms_arrays(model, z, v)
    k = np.asarray(model.stiffness)
    slip_rate = model.C * (np.asarray(model.alpha) * np.sign(v)
                           - k * z / gms_threshold(model, v)) / k
    return np.where(gms_slipping(model, z, v[..., 0]), slip_rate, v)


def gms_force(model: GMS, z: ArrayLike, v: ArrayLike) -> np.ndarray:
    """GMS friction ``F = Σ (k_i z_i + c_i dz_i/dt) + σ2 v`` [N], shape of v.

    Examples
    --------
    >>> from frictionlib.params import GMS
    >>> g = GMS(stiffness=(1e4, 1e4), alpha=(0.5, 0.5), Fc=1.0, Fs=1.0, sigma1=0.0,
    ...         sigma2=0.0)
    >>> round(float(gms_force(g, [5e-5, 2e-5], 1e-3)), 12)   # 0.5 N + 0.2 N
    0.7
    """
    z, v = _gms_arrays(model, z, v)
    k = np.asarray(model.stiffness)
    c = np.asarray(model.damping)
    return (k * z + c * gms_zdot(model, z, v[..., 0])).sum(axis=-1) + model.sigma2 * v[..., 0]


# -- any model ---------------------------------------------------------------------------------

def _require(model, kind, owner):
    if not isinstance(model, kind):
        raise ValueError(f"{owner}: friction model {model!r} is not a {kind.__name__}")


def _check_model(model, owner):
    if not isinstance(model, FRICTION_MODELS):
        raise ValueError(f"{owner}: friction model {model!r}: expected one of "
                         f"{', '.join(k.__name__ for k in FRICTION_MODELS)}")


def friction_force(model: FrictionModel, z: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Friction force [N] of any model from its state z and the velocity v [m/s].

    LuGre and DirectionalLuGre: eq. (4.2); ElastoPlastic: :func:`ep_force`;
    GMS: :func:`gms_force` (z with one deflection per block on its last axis).
    This is the F that :func:`frictionlib.simulate` records.

    Examples
    --------
    >>> from frictionlib.params import GMS
    >>> round(float(friction_force(LuGre(), 1e-5, 0.0)), 9)     # σ0 z
    1.0
    >>> round(float(friction_force(GMS(), [1e-6] * 6, 0.0)), 9)  # Σ k_i z_i
    0.1
    """
    _check_model(model, "friction_force")
    if isinstance(model, ElastoPlastic):
        return ep_force(model, z, v)
    if isinstance(model, GMS):
        return gms_force(model, z, v)
    return lugre_force(model, z, v)


def recorded_deflection(model: FrictionModel, z: ArrayLike) -> Any:
    """The deflection [m] a record shows: z itself, or for GMS Σ k_i z_i / Σ k_i.

    For GMS that is the deflection of one spring of stiffness Σ k_i (= σ0)
    holding the same elastic force as the blocks, so that the ``z`` column of
    a run means the same for every model (σ0 z is the elastic friction).

    Examples
    --------
    >>> from frictionlib.params import GMS
    >>> g = GMS(stiffness=(1e4, 3e4), alpha=(0.5, 0.5))
    >>> float(recorded_deflection(g, [4e-5, 0.0]))
    1e-05
    """
    _check_model(model, "recorded_deflection")
    if isinstance(model, GMS):
        z = np.asarray(z, dtype=float)
        k = np.asarray(model.stiffness)
        return (z * k).sum(axis=-1) / k.sum()
    return z


def initial_deflection(model: FrictionModel, z0: float | np.ndarray) -> Any:
    """The model's state for an initial deflection z0 [m] (a float; for GMS a vector).

    GMS: every block is displaced by z0 from its relaxed state, as far as its
    threshold at rest allows (|k_i z_i| ≤ α_i Fs), i.e. the point at z0 of
    the virgin curve; a sequence of N deflections is taken as given.

    Examples
    --------
    >>> from frictionlib.params import GMS
    >>> g = GMS(stiffness=(1e4, 1e4), alpha=(0.25, 0.75), Fc=1.0, Fs=1.0)
    >>> initial_deflection(g, 5e-5).tolist()              # the weak block holds only 25 µm
    [2.5e-05, 5e-05]
    """
    _check_model(model, "initial_deflection")
    if isinstance(model, GMS):
        if np.ndim(z0):
            z = np.array(z0, dtype=float)
            _gms_arrays(model, z, 0.0)
            return z
        limit = np.asarray(model.break_deflections)
        return np.clip(float(z0), -limit, limit)
    return float(z0)


def advance_deflection(model: FrictionModel, z: float | np.ndarray, v: float, h: float) -> Any:
    """The friction state after h [s] at the constant velocity v [m/s] (imposed motion).

    Stable for any p(v) h. LuGre: exact, ``z_ss + (z − z_ss) e^{−p h}``.
    ElastoPlastic: the same with α p, α frozen at the predicted midpoint
    (second order away from the edges of the stiction region). GMS: exact per
    block — a sticking block moves by v h and is stopped at its threshold α_i
    s(v) (the slip law keeps it there at constant v), a slipping block relaxes
    as ``z_eq + (z − z_eq) e^{−C h/s(v)}`` towards z_eq = α_i s(v) sgn(v)/k_i.

    Parameters
    ----------
    model : LuGre, DirectionalLuGre, ElastoPlastic or GMS
    z : float or ndarray
        State [m] (GMS: the N block deflections).
    v, h : float
        Velocity [m/s] and duration [s], h > 0.

    Examples
    --------
    >>> round(float(advance_deflection(LuGre(), 0.0, 1.0, 1.0)), 9)  # settles on g = Fc/σ0
    2e-05
    """
    _check_model(model, "advance_deflection")
    v = float(v)
    if isinstance(model, GMS):
        z = np.asarray(z, dtype=float)
        k = np.asarray(model.stiffness)
        s = float(gms_threshold(model, v))
        limit = np.asarray(model.alpha) * s / k
        slipping = gms_slipping(model, z, v)
        z_eq = limit * np.sign(v)
        relaxed = z_eq + (z - z_eq) * math.exp(-model.C * h / s)
        # a sticking block is stopped at its threshold in the direction of motion only (one
        # beyond its threshold on the other side, left there by a fall of s, is being unloaded)
        moved = z + v * h
        stuck = np.minimum(moved, limit) if v > 0 else np.maximum(moved, -limit)
        return np.where(slipping, relaxed, stuck)
    z = float(z)
    p = float(lugre_p(model, v))
    if isinstance(model, ElastoPlastic):
        z_mid = z + 0.5 * h * float(ep_zdot(model, z, v))
        p *= float(ep_alpha(model, z_mid, v))
    if p * h < 1e-12:
        return z + v * h
    z_ss = v / p
    return z_ss + (z - z_ss) * math.exp(-p * h)


# -- the Dahl model as a LuGre model; the exact LuGre state under piecewise-constant v -----------

def dahl_model(Fc: float = 2.0, sigma0: float = 1e5) -> LuGre:
    """The Dahl model (ch. 2) as a special LuGre model: Fs = Fc, σ1 = σ2 = 0.

    With g(v) = Fc/σ0 constant, (4.1) is ``ż = v − σ0 |v| z/Fc`` and (4.2) is
    ``F = σ0 z``, i.e. ``Ḟ = σ0 v (1 − F sgn(v)/Fc)``, the Dahl model of ch. 2
    (:func:`dahl_zdot`).

    Parameters
    ----------
    Fc : float
        Coulomb level [N] (§5.4: 2 N).
    sigma0 : float
        Bristle stiffness [N/m] (§5.4: 10⁵ N/m).

    Returns
    -------
    LuGre

    Examples
    --------
    >>> d = dahl_model()
    >>> (d.Fs, d.sigma1, d.sigma2), float(lugre_g(d, 0.3)) == 2.0 / 1e5    # g constant
    ((2.0, 0.0, 0.0), True)
    """
    return LuGre(sigma0=sigma0, sigma1=0.0, sigma2=0.0, Fc=Fc, Fs=Fc)


def bristle_segments(v: ArrayLike, h: ArrayLike, z0: float = 0.0,
                     friction: LuGre | None = None) -> dict[str, np.ndarray]:
    """Exact LuGre bristle state for a velocity constant on each segment.

    Parameters
    ----------
    v : array_like
        Velocity on each segment [m/s].
    h : array_like or float
        Segment durations [s], > 0.
    z0 : float
        Initial deflection [m].
    friction : LuGre, optional
        The model (§5.4 default); a LuGre only (ValueError otherwise).

    Returns
    -------
    dict of ndarray
        ``z`` (len n + 1, at the segment ends, z[0] = z0) [m]; ``int_z`` (∫z dt
        per segment) [m·s]; ``work`` (∫F v dt per segment) [J], from
        ``F v = v (σ0 z + σ1 ż + σ2 v)`` integrated exactly.

    Notes
    -----
    With v constant on a segment, (4.1) is linear in z:
    ``ż = v − p z`` with p = |v|/g(v) (eq. 7.24), so
    ``z(h) = z_ss + (z0 − z_ss) e^{−p h}``, z_ss = v/p; segments where p h is
    below 10⁻¹⁴ (v ≈ 0) use ż = v.

    Examples
    --------
    >>> seg = bristle_segments([0.01], [1.0])       # 1 s at 1 cm/s: z reaches z_ss
    >>> round(float(seg["z"][-1]) * 1e6, 3)          # z_ss = g(v) = F_C/σ0 at 1 cm/s [µm]
    20.0
    """
    friction = LuGre() if friction is None else friction
    _require(friction, LuGre, "bristle_segments")
    v = np.asarray(v, dtype=float).ravel()
    h = np.broadcast_to(np.asarray(h, dtype=float), v.shape)
    if np.any(~np.isfinite(v)) or np.any(~(h > 0)):
        raise ValueError("bristle_segments: velocities must be finite and durations > 0 s")
    p = np.asarray(lugre_p(friction, v), dtype=float)
    moving = p * h > 1e-14
    safe_p = np.where(moving, p, 1.0)
    decay = np.where(moving, np.exp(-p * h), 1.0)
    phi = np.where(moving, -np.expm1(-p * h) / safe_p, h)      # ∫₀ʰ e^{−p s} ds
    z_ss = np.where(moving, v / safe_p, 0.0)
    n = len(v)
    z = np.empty(n + 1)
    z[0] = zk = float(z0)
    for k in range(n):
        if moving[k]:
            zk = z_ss[k] + (zk - z_ss[k]) * decay[k]
        else:                                  # p h ≈ 0: ż = v, z grows linearly
            zk = zk + v[k] * h[k]
        z[k + 1] = zk
    za = z[:-1]
    int_z = np.where(moving, z_ss * h + (za - z_ss) * phi, za * h + 0.5 * v * h * h)
    work = v * (friction.sigma0 * int_z + friction.sigma1 * (z[1:] - za)
                + friction.sigma2 * v * h)
    return {"z": z, "int_z": int_z, "work": work}


# -- passivity of the LuGre map v → F (§4.1) ------------------------------------------------------

def dissipation_margin(v: ArrayLike, friction: LuGre | None = None) -> np.ndarray:
    """Worst case of ``F v − d/dt(σ0 z²/2)`` over the admissible bristle states, at velocity v.

    Along (4.1)–(4.2), with p = |v|/g(v) and ż = v − p z::

        F v − d/dt(σ0 z²/2) = σ0 p z² − σ1 p z v + (σ1 + σ2) v²

    (a quadratic in z). Its minimum over |z| ≤ F_S/σ0 (Property 1) is
    returned [W]. Where it is ≥ 0 for every |v| ≤ v̄, any input with
    |v(t)| ≤ v̄ satisfies ∫F v dt ≥ −σ0 z(0)²/2: the map is passive there, and
    ∮F v dt ≥ 0 over every such cycle.

    Parameters
    ----------
    v : array_like
        Velocity [m/s].
    friction : LuGre, optional
        The model (§5.4 default); a LuGre only (ValueError otherwise).

    Examples
    --------
    >>> float(dissipation_margin(0.0))                   # at rest nothing is dissipated
    0.0
    >>> bool(dissipation_margin(1e-3) > 0)              # slow sliding: passive (§4.1)
    True
    """
    friction = LuGre() if friction is None else friction
    _require(friction, LuGre, "dissipation_margin")
    v = np.asarray(v, dtype=float)
    p = np.asarray(lugre_p(friction, v), dtype=float)
    s0, s1, s2, zb = friction.sigma0, friction.sigma1, friction.sigma2, friction.z_max
    z_star = np.clip(s1 * v / (2 * s0), -zb, zb)          # minimiser, clipped to the bound
    return s0 * p * z_star ** 2 - s1 * p * z_star * v + (s1 + s2) * v * v


def passivity_bounds(friction: LuGre | None = None, v_search: float = 5.0) -> dict[str, Any]:
    """Sufficient conditions for passivity of the LuGre map v → F, derived from the model.

    1. **Global** (Property 1 and g(v) ≥ F_C/σ0): ``σ1 p z v ≤ σ1 v² F_S/F_C``, so
       ``F v − d/dt(σ0 z²/2) ≥ σ0 p z² + (σ2 − σ1 (F_S − F_C)/F_C) v² ≥ 0`` if
       **σ2 ≥ σ1 (F_S − F_C)/F_C**.
    2. **Local, any z**: the quadratic form in (z, v) is ≥ 0 when its
       discriminant is ≤ 0, i.e. **p(v) ≤ 4 σ0 (σ1 + σ2)/σ1²**; true for
       |v| ≤ ``v_local``.
    3. **Local, admissible z**: :func:`dissipation_margin` ≥ 0 for |v| ≤ ``v_margin``.

    Returns
    -------
    dict
        ``sigma2_needed`` [N·s/m], ``global_holds`` (bool), ``p_local`` [1/s],
        ``v_local`` [m/s], ``v_margin`` [m/s] (the first |v| where the margin
        turns negative, searched up to ``v_search``; inf if never).

    Examples
    --------
    >>> b = passivity_bounds()          # §5.4: σ1 = 495, F_S − F_C = 0.15 N, F_C = 2 N
    >>> round(b["sigma2_needed"], 2), b["global_holds"]   # σ2 = 4.6 < 37.13
    (37.12, False)
    """
    friction = LuGre() if friction is None else friction
    _require(friction, LuGre, "passivity_bounds")
    s0, s1, s2 = friction.sigma0, friction.sigma1, friction.sigma2
    needed = s1 * (friction.Fs - friction.Fc) / friction.Fc
    if s1 == 0:
        return {"sigma2_needed": 0.0, "global_holds": True, "p_local": math.inf,
                "v_local": math.inf, "v_margin": math.inf}
    p_local = 4 * s0 * (s1 + s2) / s1 ** 2
    f = lambda v: float(lugre_p(friction, v)) - p_local  # noqa: E731
    v_local = brentq(f, 1e-12, v_search) if f(v_search) > 0 else math.inf
    grid = np.geomspace(1e-5, v_search, 4000)
    bad = np.flatnonzero(dissipation_margin(grid, friction) < 0)
    v_margin = math.inf
    if len(bad):
        i = bad[0]
        lo = grid[i - 1] if i else 0.0
        v_margin = brentq(lambda v: float(dissipation_margin(v, friction)), lo, grid[i])
    return {"sigma2_needed": needed, "global_holds": s2 >= needed, "p_local": p_local,
            "v_local": v_local, "v_margin": v_margin}
