"""The parameters :func:`~frictionlib.identification.identify` fits: names, labels, models.

A LuGre model (eqs. 4.1–4.3) with the cart's mass is the parameter vector
``m, σ0, σ1, σ2, F_C, F_S, v_s`` (:func:`parameter_names`), per direction
(``_pos``/``_neg``) for a :class:`~frictionlib.params.DirectionalLuGre`, with an optional
offset force and the input delay (fitted, or held at a value the user gives).
:func:`build_model` and :func:`model_values` convert between a dict of values and the
friction model; :func:`parameter_label` gives a name its symbol and unit.

SI units throughout: kg, N/m, N·s/m, N, m/s, s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..params import DirectionalLuGre, LuGre

__all__ = ["PARAMETER_INFO", "STRIBECK_VELOCITY_RANGE", "PRESLIDING_GUESS", "base_name",
           "parameter_label", "parameter_names", "build_model", "model_values", "Coordinate",
           "ParameterSpace"]

#: Range of the Stribeck velocity searched [m/s]: 10⁻⁵ to 0.1 m/s, the range the thesis
#: quotes from its reference [4] (§5.3).
STRIBECK_VELOCITY_RANGE: tuple[float, float] = (1e-5, 0.1)

#: Presliding range Fs/σ0 [m] of the first guess: about the thesis's 2.15·10⁻⁵ m (§5.4,
#: ERRATA "consistent facts").
PRESLIDING_GUESS: float = 2e-5


#: Units and symbols of the parameters (``_pos``/``_neg`` variants share them).
PARAMETER_INFO: dict[str, tuple[str, str]] = {
    "m": ("kg", "m"), "sigma0": ("N/m", "σ0"), "sigma1": ("N·s/m", "σ1"),
    "sigma2": ("N·s/m", "σ2"), "Fc": ("N", "F_C"), "Fs": ("N", "F_S"), "vs": ("m/s", "v_s"),
    "offset": ("N", "offset"), "delay": ("s", "input delay"),
}


def base_name(name: str) -> str:
    """The parameter a name belongs to: ``"Fc_pos"`` → ``"Fc"``, ``"sigma0"`` → itself."""
    return name.rsplit("_", 1)[0] if name.endswith(("_pos", "_neg")) else name


def parameter_label(name: str) -> str:
    """Symbol and unit of a parameter name, e.g. ``"Fc_pos"`` → ``"F_C (v > 0) [N]"``.

    Examples
    --------
    >>> parameter_label("Fc_pos"), parameter_label("sigma0")
    ('F_C (v > 0) [N]', 'σ0 [N/m]')
    """
    unit, symbol = PARAMETER_INFO[base_name(name)]
    side = " (v > 0)" if name.endswith("_pos") else " (v < 0)" if name.endswith("_neg") else ""
    return f"{symbol}{side} [{unit}]"


def parameter_names(directional: bool = False, offset: bool = False,
                    stribeck: bool = True, delay: bool = False) -> tuple[str, ...]:
    """The parameters :func:`identify` fits, in order.

    ``stribeck=False``: no Stribeck drop (F_S = F_C, v_s irrelevant), the
    Coulomb + viscous structure with LuGre's bristles. ``delay``: the input delay [s]
    last (:func:`identify` always has it, fitted or held).

    Examples
    --------
    >>> parameter_names()
    ('m', 'sigma0', 'sigma1', 'sigma2', 'Fc', 'Fs', 'vs')
    >>> parameter_names(offset=True, stribeck=False, delay=True)
    ('m', 'sigma0', 'sigma1', 'sigma2', 'Fc', 'offset', 'delay')
    """
    per_side = ("sigma2", "Fc", "Fs", "vs") if stribeck else ("sigma2", "Fc")
    if directional:
        names = ["m", "sigma0", "sigma1"] + [f"{p}_{s}" for p in per_side for s in ("pos", "neg")]
    else:
        names = ["m", "sigma0", "sigma1", *per_side]
    return tuple(names + (["offset"] if offset else []) + (["delay"] if delay else []))


def build_model(values: Mapping[str, float], directional: bool = False,
                delta: float = 2.0) -> LuGre | DirectionalLuGre:
    """LuGre or DirectionalLuGre from a dict of parameter values (names of :func:`parameter_names`).

    Examples
    --------
    >>> build_model(dict(m=2.0, sigma0=1e5, sigma1=495.0, sigma2=4.6, Fc=2.0, Fs=2.15,
    ...                  vs=0.005)) == LuGre()
    True
    """
    v = values
    if directional:
        def side(s: str) -> LuGre:
            return LuGre(sigma0=v["sigma0"], sigma1=v["sigma1"], sigma2=v[f"sigma2_{s}"],
                         Fc=v[f"Fc_{s}"], Fs=v[f"Fs_{s}"], vs=v[f"vs_{s}"], delta=delta)
        return DirectionalLuGre(side("pos"), side("neg"))
    return LuGre(sigma0=v["sigma0"], sigma1=v["sigma1"], sigma2=v["sigma2"], Fc=v["Fc"],
                 Fs=v["Fs"], vs=v["vs"], delta=delta)


def model_values(friction: LuGre | DirectionalLuGre) -> dict[str, float]:
    """The parameter dict of a LuGre/DirectionalLuGre (inverse of :func:`build_model`)."""
    if isinstance(friction, DirectionalLuGre):
        out = {"sigma0": friction.sigma0, "sigma1": friction.sigma1}
        for s, side in (("pos", friction.positive), ("neg", friction.negative)):
            for p in ("sigma2", "Fc", "Fs", "vs"):
                out[f"{p}_{s}"] = getattr(side, p)
        return out
    if isinstance(friction, LuGre):
        return {p: getattr(friction, p) for p in ("sigma0", "sigma1", "sigma2", "Fc", "Fs",
                                                  "vs")}
    raise ValueError(f"model_values: {friction!r} is not a LuGre or DirectionalLuGre")


# -- the search space of the output-error fit ------------------------------------------------

@dataclass(frozen=True)
class Coordinate:
    """One free parameter as the search sees it.

    Attributes
    ----------
    name : str
        Its name (:func:`parameter_names`).
    kind : {"log", "ratio", "linear"}
        Fitted as its logarithm (a positive parameter), as F_S/F_C − 1, or as itself
        (the offset [N], the delay [s]).
    low, high : float
        Search bounds in that coordinate.
    step : float
        Finite-difference step of the Jacobian in that coordinate: 10⁻³ (a 0.1 % change of
        a log-parameter), 10⁻³ F_C for the offset, a fiftieth of a sample for the delay.
    """

    name: str
    kind: str
    low: float
    high: float
    step: float = 1e-3


class ParameterSpace:
    """Maps internal coordinates θ ↔ parameter values (logs where scales differ by decades).

    Parameters
    ----------
    names : sequence of str
        Every parameter (:func:`parameter_names`).
    fixed : mapping
        The parameters held fixed → value (SI).
    start : mapping
        Starting values (SI).
    bounds : mapping
        Free parameter → (low, high) in its coordinate.
    steps : mapping, optional
        Free parameter → finite-difference step in its coordinate (default 10⁻³).
    """

    def __init__(self, names: Sequence[str], fixed: Mapping[str, float],
                 start: Mapping[str, float], bounds: Mapping[str, tuple[float, float]],
                 steps: Mapping[str, float] | None = None) -> None:
        self.names = tuple(names)
        self.fixed = dict(fixed)
        self.coords: list[Coordinate] = []
        for name in names:
            if name in self.fixed:
                continue
            base = base_name(name)
            kind = "ratio" if base == "Fs" else "linear" if base in ("offset", "delay") \
                else "log"
            lo, hi = bounds[name]
            self.coords.append(Coordinate(name, kind, lo, hi, (steps or {}).get(name, 1e-3)))
        self.start = dict(start)

    @property
    def free(self) -> tuple[str, ...]:
        """Names of the free parameters, in the order of θ."""
        return tuple(c.name for c in self.coords)

    def lower(self) -> np.ndarray:
        """Lower bounds of θ."""
        return np.array([c.low for c in self.coords])

    def upper(self) -> np.ndarray:
        """Upper bounds of θ."""
        return np.array([c.high for c in self.coords])

    def steps(self) -> np.ndarray:
        """Finite-difference steps of θ."""
        return np.array([c.step for c in self.coords])

    def to_theta(self, values: Mapping[str, float]) -> np.ndarray:
        """θ of the given parameter values, clipped to the bounds."""
        out = []
        for c in self.coords:
            if c.kind == "log":
                out.append(math.log(values[c.name]))
            elif c.kind == "ratio":
                fc = values[c.name.replace("Fs", "Fc")]
                out.append(values[c.name] / fc - 1.0)
            else:
                out.append(values[c.name])
        return np.clip(np.array(out, dtype=float), self.lower(), self.upper())

    def values(self, theta: np.ndarray) -> dict[str, float]:
        """Every parameter's value (the fixed ones included) at θ."""
        v = dict(self.fixed)
        ratios = []
        for c, th in zip(self.coords, theta):
            if c.kind == "log":
                v[c.name] = math.exp(th)
            elif c.kind == "ratio":
                ratios.append((c.name, th))
            else:
                v[c.name] = float(th)
        for name, r in ratios:
            v[name] = v[name.replace("Fs", "Fc")] * (1.0 + max(0.0, r))
        return v

    def gradient(self, theta: np.ndarray) -> np.ndarray:
        """d(parameter values, in ``self.names`` order of the free ones)/dθ at θ."""
        v = self.values(theta)
        free = self.free
        G = np.zeros((len(free), len(free)))
        for j, c in enumerate(self.coords):
            if c.kind == "log":
                G[j, j] = v[c.name]
                if base_name(c.name) == "Fc":
                    fs_name = c.name.replace("Fc", "Fs")
                    if fs_name in free:
                        G[free.index(fs_name), j] = v[fs_name]
            elif c.kind == "ratio":
                G[j, j] = v[c.name.replace("Fs", "Fc")]
            else:
                G[j, j] = 1.0
        return G

