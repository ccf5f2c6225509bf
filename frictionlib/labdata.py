"""Generator of the simulated lab data in ``frictionlib/data/`` (``python -m frictionlib.labdata``).

The "lab plant" is deliberately *not* the thesis's model (§5.4), so that an
identification that merely echoes the thesis's numbers is caught:

- friction higher for positive motion (:class:`~frictionlib.params.DirectionalLuGre`,
  as §5.4 observes on the real cart), and a mass of 2.1 kg instead of 2.0 kg;
- a small position-dependent ripple force ``A sin(2π x/λ + φ)`` along the
  track (the non-uniform track of §5.5), added through ``simulate``'s
  ``external_force``;
- encoder quantisation (3 600 counts/rev on a 0.026 m pulley, one count
  2π·0.026/3600 ≈ 45.4 µm), an 8-bit DAC on ±24 V (the logged ``u`` is the
  applied voltage), and white noise on the velocity measurement.

Every run is seeded (:data:`SEED`), so the files are reproducible bit for bit
on one platform. The plant's true parameters are written to
``lab_truth.json``; :func:`shipped_plant` reads them back as the :class:`LabPlant`
the packaged files were made with (the truth an identification is judged against).
These are simulated measurements, not the thesis's recordings.

``python -m frictionlib.labdata --out DIR`` writes the files into ``DIR``; only
``--write-package-data`` regenerates the package's own ``frictionlib/data/`` files.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .datasets import load_lab_truth
from .params import Cart, DirectionalLuGre, LuGre, Sensing, validate_number
from .simulation import simulate_open_loop

__all__ = ["SEED", "LabPlant", "DEFAULT_LAB_PLANT", "shipped_plant", "GLIDE_VOLTAGES", "run",
           "make_glides", "make_velocity_step", "make_open_loop", "make_presliding",
           "PACKAGE_DATA", "write_all", "main"]

#: The package's data folder, which only ``write_all(PACKAGE_DATA)`` or
#: ``python -m frictionlib.labdata --write-package-data`` rewrites.
PACKAGE_DATA: Path = Path(__file__).resolve().parent / "data"

#: Seed of all randomness in the generator.
SEED: int = 20_05_1999

#: The 20 glide voltages of §5.3: 4 V to 13.5 V in 0.5 V steps [V].
GLIDE_VOLTAGES: tuple[float, ...] = tuple(np.round(np.arange(4.0, 13.51, 0.5), 3))

#: Open-loop inputs of figs. 5.2–5.4: name → (u(t) [V], duration [s]).
OPEN_LOOP_INPUTS: dict[str, tuple[Callable[[float], float], float]] = {
    "ramp": (lambda t: 2.0 * t, 3.0),
    "decreasing": (lambda t: 10.0 / (1.0 + 2.0 * t), 3.0),
    "sine": (lambda t: 6.0 * math.sin(2.0 * t), 2.0 * math.pi),
}


def _default_friction():
    # Positive motion: higher Coulomb, static and viscous friction (§5.4); the
    # negative side a little below the thesis's values. σ0, σ1, δ are shared.
    pos = LuGre(sigma0=1e5, sigma1=495.0, sigma2=4.9, Fc=2.3, Fs=2.5, vs=0.008)
    neg = LuGre(sigma0=1e5, sigma1=495.0, sigma2=4.4, Fc=1.8, Fs=1.95, vs=0.006)
    return DirectionalLuGre(pos, neg)


@dataclass(frozen=True)
class LabPlant:
    """The simulated lab apparatus that produces the data files.

    Parameters
    ----------
    friction : LuGre or DirectionalLuGre
        The true friction.
    cart : Cart
        True mass [kg], force constant [N/V], voltage limit [V].
    ripple_amplitude : float
        Amplitude A of the position-dependent force ``A sin(2π x/λ + φ)`` [N], ≥ 0.
    ripple_wavelength : float
        λ [m], > 0.
    ripple_phase : float
        φ [rad].
    sensing : Sensing
        Encoder and DAC (velocity is computed by :func:`run`, not by ``sensing``).
    velocity_noise : float
        Standard deviation of the white noise on the measured velocity [m/s], ≥ 0.
    sample_rate : float
        Logging rate [Hz].
    """

    friction: LuGre | DirectionalLuGre = field(default_factory=_default_friction)
    cart: Cart = Cart(m=2.1, K=0.667, u_max=24.0)
    ripple_amplitude: float = 0.08
    ripple_wavelength: float = 0.04
    ripple_phase: float = 0.7
    sensing: Sensing = Sensing(counts_per_rev=3600, pulley_radius=0.026, dac_bits=8)
    velocity_noise: float = 0.01
    sample_rate: float = 1000.0

    def __post_init__(self) -> None:
        if not isinstance(self.friction, (LuGre, DirectionalLuGre)):
            raise ValueError(f"LabPlant.friction = {self.friction!r}: LuGre or DirectionalLuGre")
        if not isinstance(self.cart, Cart) or not isinstance(self.sensing, Sensing):
            raise ValueError("LabPlant: cart must be a Cart and sensing a Sensing")
        validate_number("LabPlant", "ripple_amplitude", self.ripple_amplitude, low=0,
                        allowed="must be >= 0 N")
        validate_number("LabPlant", "ripple_wavelength", self.ripple_wavelength, low=0,
                        low_open=True, allowed="must be > 0 m")
        validate_number("LabPlant", "ripple_phase", self.ripple_phase, allowed="in rad")
        validate_number("LabPlant", "velocity_noise", self.velocity_noise, low=0,
                        allowed="must be >= 0 m/s")
        validate_number("LabPlant", "sample_rate", self.sample_rate, low=0, low_open=True,
                        allowed="must be > 0 Hz")

    def ripple(self, t: float, x: float, v: float) -> float:
        """The position-dependent track force [N] at position x [m] (``external_force``)."""
        return self.ripple_amplitude * math.sin(2.0 * math.pi * x / self.ripple_wavelength
                                                + self.ripple_phase)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> LabPlant:
        """The plant a :meth:`to_dict` description (e.g. ``lab_truth.json``) describes.

        The friction comes back as a :class:`DirectionalLuGre` (a symmetric plant is
        described with two equal sides).

        Examples
        --------
        >>> LabPlant.from_dict(DEFAULT_LAB_PLANT.to_dict()) == DEFAULT_LAB_PLANT
        True
        """
        fr, s, ripple = d["friction"], d["sensing"], d["ripple"]
        return cls(friction=DirectionalLuGre(LuGre(**fr["positive"]), LuGre(**fr["negative"])),
                   cart=Cart(**d["cart"]), ripple_amplitude=ripple["amplitude"],
                   ripple_wavelength=ripple["wavelength"], ripple_phase=ripple["phase"],
                   sensing=Sensing(counts_per_rev=s["counts_per_rev"],
                                   pulley_radius=s["pulley_radius"],
                                   encoder_phase=s["encoder_phase"], dac_bits=s["dac_bits"]),
                   velocity_noise=d["velocity_noise"], sample_rate=d["sample_rate"])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (SI units)."""
        def lugre(fr):
            return {k: getattr(fr, k) for k in ("sigma0", "sigma1", "sigma2", "Fc", "Fs", "vs",
                                                "delta")}
        fr = self.friction
        friction = ({"positive": lugre(fr.positive), "negative": lugre(fr.negative)}
                    if isinstance(fr, DirectionalLuGre)
                    else {"positive": lugre(fr), "negative": lugre(fr)})
        s = self.sensing
        return {
            "friction": friction,
            "cart": {"m": self.cart.m, "K": self.cart.K, "u_max": self.cart.u_max},
            "ripple": {"amplitude": self.ripple_amplitude, "wavelength": self.ripple_wavelength,
                       "phase": self.ripple_phase},
            "sensing": {"counts_per_rev": s.counts_per_rev, "pulley_radius": s.pulley_radius,
                        "resolution": s.resolution, "encoder_phase": s.encoder_phase,
                        "dac_bits": s.dac_bits},
            "velocity_noise": self.velocity_noise,
            "sample_rate": self.sample_rate,
        }


DEFAULT_LAB_PLANT: LabPlant = LabPlant()


def shipped_plant() -> LabPlant:
    """The lab plant the packaged data were made with, read from ``lab_truth.json``.

    Its friction (higher for positive motion, F_C 2.3 N against 1.8 N, as the thesis
    observes in fig. 5.4 and §8.2) and cart are the truth the notebooks' identifications
    are compared with; reading them from the file keeps that truth the one the shipped
    measurements came from.

    Examples
    --------
    >>> plant = shipped_plant()
    >>> plant.friction.positive.Fc, plant.friction.negative.Fc, plant.cart.m   # N, N, kg
    (2.3, 1.8, 2.1)
    """
    return LabPlant.from_dict(load_lab_truth())


def run(plant: LabPlant, voltage: Callable[[float], float], duration: float,
        rng: np.random.Generator, *, initial_x: float = 0.0) -> pd.DataFrame:
    """One logged open-loop run on the lab plant.

    Parameters
    ----------
    plant : LabPlant
    voltage : callable
        Requested u(t) [V]; the log holds the DAC's applied value.
    duration : float
        [s].
    rng : numpy.random.Generator
        Source of the velocity noise.
    initial_x : float
        Start position [m] (at rest, bristles relaxed).

    Returns
    -------
    pandas.DataFrame
        ``t`` [s], ``u`` [V], ``x_meas`` [m] (encoder), ``v_meas`` [m/s]
        (backward difference of ``x_meas`` over one sample plus white noise;
        it describes the velocity half a sample before ``t``), ``x_true`` [m].
    """
    res = simulate_open_loop(voltage, duration, plant.sample_rate, friction=plant.friction,
                             cart=plant.cart, sensing=plant.sensing,
                             external_force=plant.ripple, initial_state=(initial_x, 0.0, 0.0))
    d = res.data
    x_meas = d["x_meas"].to_numpy()
    v_meas = np.concatenate([[0.0], np.diff(x_meas) * plant.sample_rate])
    v_meas = v_meas + rng.normal(0.0, plant.velocity_noise, v_meas.size)
    return pd.DataFrame({"t": d["t"].to_numpy(), "u": d["u"].to_numpy(), "x_meas": x_meas,
                         "v_meas": v_meas, "x_true": d["x"].to_numpy()})


def _constant(u: float) -> Callable[[float], float]:
    """The input ``u(t) = u`` [V]."""
    return lambda t: u


def make_glides(plant: LabPlant = DEFAULT_LAB_PLANT, rng: np.random.Generator | None = None,
                voltages: Sequence[float] = GLIDE_VOLTAGES, *, duration: float = 4.5,
                window: float = 1.0) -> pd.DataFrame:
    """Steady glides at constant voltage in both directions (§5.3, eq. 5.8).

    Each glide starts at rest, runs ``duration`` seconds (≥ 8 mechanical time
    constants m/σ2 for the default plant, so the transient has decayed below
    the noise) and reports the mean measured velocity over the last
    ``window`` seconds — ΔPosition/Δtime plus the mean of the noise.
    Positive glides start at x = −4 m, negative ones at +4 m: the simulated
    track is long enough for any glide, unlike the real one.

    Returns
    -------
    pandas.DataFrame
        ``glide``, ``direction`` (±1), ``u`` applied voltage [V], ``v_ss``
        [m/s], ``F_ss = K u`` [N], ``K`` [N/V].
    """
    rng = np.random.default_rng(SEED) if rng is None else rng
    rows: list[dict[str, Any]] = []
    n_window = int(round(window * plant.sample_rate))
    for direction in (1, -1):
        for u0 in voltages:
            log = run(plant, _constant(direction * u0), duration, rng,
                      initial_x=-4.0 * direction)
            tail = log.iloc[-n_window:]
            u_applied = float(tail["u"].mean())
            rows.append({"glide": len(rows), "direction": direction, "u": u_applied,
                         "v_ss": float(tail["v_meas"].mean()),
                         "F_ss": plant.cart.K * u_applied, "K": plant.cart.K})
    return pd.DataFrame(rows)


def make_velocity_step(plant: LabPlant = DEFAULT_LAB_PLANT,
                       rng: np.random.Generator | None = None, *, amplitude: float = 12.0,
                       t_step: float = 0.1, duration: float = 3.0) -> pd.DataFrame:
    """Velocity response to a voltage step of ``amplitude`` [V] at ``t_step`` [s].

    The experiment of eqs. (5.9)–(5.13).
    """
    rng = np.random.default_rng(SEED + 1) if rng is None else rng
    log = run(plant, lambda t: amplitude if t >= t_step - 1e-12 else 0.0, duration, rng,
              initial_x=-1.5)
    return log.drop(columns="x_true")


def make_open_loop(kind: str, plant: LabPlant = DEFAULT_LAB_PLANT,
                   rng: np.random.Generator | None = None) -> pd.DataFrame:
    """Open-loop log of figs. 5.2–5.4: ``kind`` in {"ramp", "decreasing", "sine"}."""
    if kind not in OPEN_LOOP_INPUTS:
        raise ValueError(f"make_open_loop(kind={kind!r}): allowed {', '.join(OPEN_LOOP_INPUTS)}")
    voltage, duration = OPEN_LOOP_INPUTS[kind]
    rng = np.random.default_rng(SEED + 2 + list(OPEN_LOOP_INPUTS).index(kind)) \
        if rng is None else rng
    return run(plant, voltage, duration, rng).drop(columns="x_true")


def presliding_force(t: float, peak: float = 1.7, ramp: float = 3.0, hold: float = 1.0) -> float:
    """Applied force [N] of the presliding test (fig. 5.8).

    Up to +peak, hold, down to −peak, up to +peak.
    """
    rate = peak / ramp
    t1, t2 = ramp, ramp + hold
    t3 = t2 + 2 * ramp
    t4 = t3 + 2 * ramp
    if t < t1:
        return rate * t
    if t < t2:
        return peak
    if t < t3:
        return peak - rate * (t - t2)
    if t < t4:
        return -peak + rate * (t - t3)
    return peak


def make_presliding(plant: LabPlant = DEFAULT_LAB_PLANT, rng: np.random.Generator | None = None,
                    *, peak: float = 1.7, ramp: float = 3.0, hold: float = 1.0) -> pd.DataFrame:
    """Presliding test of fig. 5.8: the force ramped slowly to ±``peak`` [N], below F_S.

    Logged at 200 Hz (the motion is slow). Columns ``t`` [s], ``u`` [V],
    ``force = K u`` [N], ``x_meas`` [m], ``x_true`` [m].
    """
    rng = np.random.default_rng(SEED + 5) if rng is None else rng
    slow = replace(plant, sample_rate=200.0)
    K = plant.cart.K
    duration = 4 * ramp + hold
    log = run(slow, lambda t: presliding_force(t, peak, ramp, hold) / K, duration, rng)
    log.insert(2, "force", K * log["u"].to_numpy())
    return log.drop(columns="v_meas")


def _header(text):
    return "".join(f"# {line}\n" for line in text.strip().splitlines())


def write_all(folder: str | Path, plant: LabPlant = DEFAULT_LAB_PLANT,
              seed: int = SEED) -> dict[str, int]:
    """Regenerate every lab file and ``lab_truth.json`` in ``folder`` (created if needed).

    The package's own files are rewritten only when ``folder`` is :data:`PACKAGE_DATA`.

    Returns
    -------
    dict
        file name → size in bytes.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    # One child generator per file, so regenerating one file never shifts another's noise.
    rngs = rng.spawn(6)
    tables = {
        "lab_glides.csv": (make_glides(plant, rngs[0]), 9),
        "lab_velocity_step.csv": (make_velocity_step(plant, rngs[1]), 7),
        "lab_open_loop_ramp.csv": (make_open_loop("ramp", plant, rngs[2]), 7),
        "lab_open_loop_decreasing.csv": (make_open_loop("decreasing", plant, rngs[3]), 7),
        "lab_open_loop_sine.csv": (make_open_loop("sine", plant, rngs[4]), 7),
        "lab_presliding.csv": (make_presliding(plant, rngs[5]), 9),
    }
    note = ("Simulated measurements of the frictionlib lab plant (not the thesis's recordings); "
            f"made by `python -m frictionlib.labdata` (seed {seed}). SI units; see README.md.")
    sizes = {}
    for name, (table, digits) in tables.items():
        path = folder / name
        with path.open("w", encoding="utf-8", newline="\n") as fh:
            fh.write(_header(note))
            table.to_csv(fh, index=False, float_format=f"%.{digits}g")
        sizes[name] = path.stat().st_size
    truth = {"description": note, "seed": seed, **plant.to_dict()}
    path = folder / "lab_truth.json"
    path.write_text(json.dumps(truth, indent=2) + "\n", encoding="utf-8")
    sizes[path.name] = path.stat().st_size
    return sizes


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m frictionlib.labdata``: write the lab files where asked, print their sizes."""
    parser = argparse.ArgumentParser(
        prog="python -m frictionlib.labdata",
        description="Regenerate the simulated lab data (seeded, reproducible).")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--out", metavar="DIR", help="write the files into DIR")
    where.add_argument("--write-package-data", action="store_true",
                       help=f"rewrite the package's own files in {PACKAGE_DATA}")
    args = parser.parse_args(argv)
    folder = PACKAGE_DATA if args.write_package_data else Path(args.out)
    for name, size in write_all(folder).items():
        print(f"{name:32s} {size / 1024:8.1f} kB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
