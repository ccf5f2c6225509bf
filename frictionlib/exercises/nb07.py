"""Exercises of notebook 07_new_controller (see :mod:`frictionlib.exercises`)."""

from __future__ import annotations

import numpy as np

from ..design import dynamic_feedback_gains, integral_gain, lyapunov_P
from ..params import Cart, LuGre
from . import Exercise, Mistake

# --------------------------------------------------------------------------------------
# Notebook 07: the new dynamic-feedback controller
# --------------------------------------------------------------------------------------

_POLE_1 = -10 + 10j   # 07.1
_POLE_2 = -4 + 4j     # 07.3 (and 07.1's mistake)
_POLE_P = -6 + 6j     # 07.2 (notebook 07 §1 prints P for the thesis's −4 ± 4i)
_GAMMA, _H, _L = 1e9, 20.0, 0.1
_STEP = 0.005         # 07.3: the cart at rest 5 mm short of the target [m]


def _alpha(pole, m=None):
    return dynamic_feedback_gains(pole, Cart().m if m is None else m)


def _p22(m_in_A=True, transposed=False):
    alpha, beta = _alpha(_POLE_P)
    m = Cart().m
    if transposed:  # A P + P Aᵀ = −T instead of P A + Aᵀ P = −T
        from scipy.linalg import solve_continuous_lyapunov
        A = np.array([[0.0, 1.0], [alpha / m, beta / m]])
        return float(solve_continuous_lyapunov(A, -np.diag([_H, _L]))[1, 1])
    return float(lyapunov_P(alpha, beta, _H, _L, m if m_in_A else 1.0)[1, 1])


def _ki(pole, m=None):
    return integral_gain(_alpha(pole, m)[0], _GAMMA, _H, LuGre())


def _time_to_break_away(k_i):
    """Seconds of integral action |k_i e| t until α e + k_i e t reaches F_S, from rest."""
    alpha = abs(_alpha(_POLE_2)[0])
    return (LuGre().Fs - alpha * _STEP) / abs(k_i * _STEP)


EXERCISES = (
    Exercise(
        "07.1",
        "The new controller with poles at −10 ± 10i, γ = σ0·10⁴ = 10⁹ and h = 20 (m = 2 kg, "
        "σ0 = 10⁵ N/m). What is the integral gain k_i = σ0² h/(γ α) at rest, with its sign, "
        "in the convention K u = α e1 + …? Answer in N/(m·s).",
        "N/(m·s)", lambda: _ki(_POLE_1),
        mistakes=(
            Mistake(lambda: _ki(_POLE_1, m=1.0),
                    "you dropped the mass from α = −m(b1² + b2²) — the slip behind the thesis's "
                    "6.3 at −4 ± 4i (ERRATA E5)."),
            Mistake(lambda: _ki(_POLE_2),
                    "that is k_i at the thesis's −4 ± 4i; the question is about −10 ± 10i."),
        ),
        hint="α from eq. (7.48), then ERRATA E5."),
    Exercise(
        "07.2",
        "For poles −6 ± 6i (m = 2 kg) and T = diag(h, l) = diag(20, 0.1), what is the entry "
        "P22 of the solution of P A + Aᵀ P = −T, A = [[0, 1], [α/m, β/m]] (§7.4)? "
        "Answer as a plain number (SI units, h and l as printed).",
        "SI units", lambda: _p22(),
        mistakes=(
            Mistake(lambda: _p22(m_in_A=False),
                    "you used A = [[0, 1], [α, β]]: the closed loop is m ë = α e1 + β e2, so the "
                    "second row of A is divided by m (eq. 7.30)."),
            Mistake(lambda: _p22(transposed=True),
                    "you solved A P + P Aᵀ = −T; Lyapunov's equation here is P A + Aᵀ P = −T "
                    "(scipy's solve_continuous_lyapunov(a, q) solves a X + X aᴴ = q: pass Aᵀ)."),
        ),
        rtol=0.005),
    Exercise(
        "07.3",
        "Poles −4 ± 4i, γ = 10⁹, h = 20. The cart rests 5 mm short of the target, v = 0, and the "
        "encoder sees no motion, so only α e1 and the integral action k_i e1 t act (ẑ starts at "
        "0). How long until the commanded force |α e1| + |k_i e1| t reaches F_S = 2.15 N? "
        "Answer in s.",
        "s", lambda: _time_to_break_away(_ki(_POLE_2)),
        mistakes=(
            Mistake(lambda: _time_to_break_away(6.3),
                    "you used the thesis's printed k_i ≈ 6.3; ERRATA E5 corrects it."),
            Mistake(lambda: LuGre().Fs / abs(_ki(_POLE_2) * _STEP),
                    "the proportional part |α e1| already supplies part of F_S from t = 0."),
        ),
        rtol=0.01),
)
