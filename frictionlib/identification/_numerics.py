"""Numerics shared by the identification modules: checked 1-D arrays and least squares."""

from __future__ import annotations

import contextlib
import ctypes
import math
from collections.abc import Iterator
from typing import Any

import numpy as np

#: (setter, getter) symbol names of the OpenBLAS builds numpy and scipy ship.
_OPENBLAS_SYMBOLS: tuple[tuple[str, str], ...] = (
    ("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
    ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
    ("openblas_set_num_threads", "openblas_get_num_threads"),
)


def _openblas_libraries() -> list[tuple[Any, Any]]:
    """(set, get) of every OpenBLAS loaded in this process (Linux: by /proc/self/maps)."""
    try:
        with open("/proc/self/maps", encoding="utf-8") as maps:
            paths = sorted({line.split()[-1] for line in maps if "openblas" in line.lower()
                            and line.split()[-1].startswith("/")})
    except OSError:
        return []
    found = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for set_name, get_name in _OPENBLAS_SYMBOLS:
            setter, getter = getattr(lib, set_name, None), getattr(lib, get_name, None)
            if setter is not None and getter is not None:
                getter.restype = ctypes.c_int
                found.append((setter, getter))
                break
    return found


@contextlib.contextmanager
def blas_threads(n: int) -> Iterator[None]:
    """BLAS/LAPACK on at most ``n`` threads inside the block (restored after it).

    The fit's linear algebra is small and frequent — the SVD of a 20 000 × 8 Jacobian in
    every step of each start — and OpenBLAS's threads, spinning beside the compiled kernel's
    on the same cores, cost ten times the work (53 ms of CPU for that SVD on 2 threads
    against 5 ms on one, this 2-core machine). ``threadpoolctl`` limits them where it is
    installed; else the OpenBLAS builds that numpy and scipy load are asked directly; else
    nothing changes.

    Examples
    --------
    >>> with blas_threads(1):
    ...     float(np.linalg.svd(np.eye(3), compute_uv=False).sum())
    3.0
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        libraries = _openblas_libraries()
        before = [int(get()) for _, get in libraries]
        for set_, _ in libraries:
            set_(ctypes.c_int(n))
        try:
            yield
        finally:
            for (set_, _), k in zip(libraries, before):
                set_(ctypes.c_int(k))
        return
    with threadpool_limits(limits=n, user_api="blas"):
        yield


def correlation_length(r: np.ndarray) -> int:
    """First lag at which the autocorrelation of r drops below 1/e (≥ 1, ≤ len/4).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> correlation_length(rng.normal(size=1000))            # white: one sample
    1
    >>> correlation_length(np.sin(np.arange(1000) / 50.0)) > 50
    True
    """
    n = r.size
    r = r - r.mean()
    denom = float(r @ r)
    if denom == 0 or n < 8:
        return 1
    # Autocorrelation by FFT (zero-padded: no wrap-around).
    f = np.fft.rfft(r, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n] / denom
    below = np.nonzero(acf < 1.0 / math.e)[0]
    lag = int(below[0]) if below.size else n
    return int(min(max(lag, 1), max(1, n // 4)))


def as_1d(name: str, values: Any, owner: str) -> np.ndarray:
    """``values`` as a finite 1-D float array, or ValueError naming ``owner`` and ``name``."""
    try:
        arr = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{owner}: {name} must be an array of numbers") from None
    if arr.size == 0:
        raise ValueError(f"{owner}: {name} is empty")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{owner}: {name} contains NaN or infinite values; remove them first")
    return arr


def ols(A: np.ndarray, y: np.ndarray, robust: bool = False) -> tuple:
    """Ordinary least squares with standard errors: θ, se, residuals, cov, cond(A), dof.

    ``robust=False``: the classical ``s² (AᵀA)⁻¹``. ``robust=True``: the larger,
    per parameter, of that and the HC3 (jackknife-like) sandwich
    ``(AᵀA)⁻¹ Aᵀ diag(r_i²/(1 − h_i)²) A (AᵀA)⁻¹`` — it does not assume equal
    errors, and it grows without bound for a parameter that rests on a single
    observation (leverage h_i → 1), whose own error the residuals cannot show.
    """
    n, p = A.shape
    theta, *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - A @ theta
    dof = n - p
    s2 = float(resid @ resid) / dof if dof > 0 else math.nan
    # (AᵀA)⁻¹ through the SVD of A: the same matrix, without squaring the condition number.
    u, sv, vt = np.linalg.svd(A, full_matrices=False)
    inv = (vt.T / sv**2) @ vt
    cov = s2 * inv
    if robust:
        leverage = np.sum(u**2, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            w = resid**2 / np.maximum(1.0 - leverage, 0.0) ** 2
        w = np.where(np.isfinite(w), w, np.inf if np.any(resid != 0) else 0.0)
        B = A.T @ (A * w[:, None]) if np.all(np.isfinite(w)) else None
        hc3 = inv @ B @ inv if B is not None else np.full_like(inv, np.inf)
        diag = np.maximum(np.diag(cov), np.diag(hc3))
        cov = cov.copy()
        np.fill_diagonal(cov, diag)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    return theta, np.sqrt(np.diag(cov)), resid, cov, cond, dof

