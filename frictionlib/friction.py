"""Friction models of thesis ch. 2 and 4, vectorised over numpy arrays.

Static maps (Coulomb, viscous, static + Coulomb + viscous, exponential
Stribeck), the Dahl model and the LuGre model of eqs. (4.1)–(4.3) with the
steady-state curve (5.2) in its corrected form (ERRATA E1). All velocities in
m/s, forces in N, deflections in m.
"""

from __future__ import annotations

import numpy as np

from .params import DirectionalLuGre, LuGre

__all__ = [
    "coulomb", "viscous", "static_coulomb_viscous", "stribeck",
    "dahl_zdot", "dahl_force",
    "lugre_g", "lugre_p", "lugre_z_ss", "lugre_zdot", "lugre_force", "steady_state_friction",
]


def _sign(v):
    return np.sign(np.asarray(v, dtype=float))


def coulomb(v, Fc):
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


def viscous(v, sigma2):
    """Viscous friction ``σ2 v`` [N] for velocity ``v`` [m/s] and ``σ2`` [N·s/m]."""
    return sigma2 * np.asarray(v, dtype=float)


def static_coulomb_viscous(v, Fc, Fs, sigma2, applied_force=0.0):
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


def stribeck(v, Fc, Fs, vs, sigma2=0.0, delta=2.0):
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


def dahl_zdot(z, v, sigma0, Fc):
    """Dahl model (ch. 2): ``dz/dt = v − σ0 |v| z / Fc`` [m/s], friction σ0 z."""
    return v - sigma0 * np.abs(v) * z / Fc


def dahl_force(z, sigma0):
    """Dahl friction force ``σ0 z`` [N] for deflection ``z`` [m]."""
    return sigma0 * np.asarray(z, dtype=float)


def _params_for(model, v):
    """Per-sample (Fc, Fs, vs, σ2, δ) arrays for a LuGre or DirectionalLuGre model."""
    if isinstance(model, LuGre):
        return model.Fc, model.Fs, model.vs, model.sigma2, model.delta
    if isinstance(model, DirectionalLuGre):
        pos = np.asarray(v, dtype=float) >= 0
        pick = [np.where(pos, getattr(model.positive, n), getattr(model.negative, n))
                for n in ("Fc", "Fs", "vs", "sigma2", "delta")]
        return tuple(pick)
    raise ValueError(f"friction model {model!r}: expected LuGre or DirectionalLuGre")


def lugre_g(model, v):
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


def lugre_p(model, v):
    """The rate ``p(v) = |v|/g(v)`` of eq. (7.24) [1/s]."""
    v = np.asarray(v, dtype=float)
    return np.abs(v) / lugre_g(model, v)


def lugre_z_ss(model, v):
    """Steady-state deflection ``z_ss = g(v) sgn(v)`` [m] (ch. 4).

    Examples
    --------
    >>> [round(z * 1e6, 2) for z in lugre_z_ss(LuGre(), [-1.0, 1.0]).tolist()]   # µm
    [-20.0, 20.0]
    """
    return lugre_g(model, v) * _sign(v)


def lugre_zdot(model, z, v):
    """Bristle dynamics, eq. (4.1): ``dz/dt = v − p(v) z`` [m/s]."""
    return np.asarray(v, dtype=float) - lugre_p(model, v) * np.asarray(z, dtype=float)


def lugre_force(model, z, v):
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


def steady_state_friction(model, v):
    """Steady-state LuGre friction, eq. (5.2) with ERRATA E1 [N].

    ``F_ss = (Fc + (Fs − Fc) e^{−(v/vs)²}) sgn(v) + σ2 v``: at v → 0⁺ it tends
    to Fs (2.15 N with the §5.4 values), not to the printed Fs + 2 Fc.
    """
    v = np.asarray(v, dtype=float)
    Fc, Fs, vs, sigma2, delta = _params_for(model, v)
    return stribeck(v, Fc, Fs, vs, sigma2, delta)

