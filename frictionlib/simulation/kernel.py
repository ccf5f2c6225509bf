"""The compiled sampled-data loop: the same arithmetic as :mod:`frictionlib.simulation`, in numba.

The Python loop ``frictionlib.simulation._loop`` is the readable reference that
learners study and extend; this module is the same loop for the built-in
pieces, compiled with numba (``@njit(cache=True)``, no ``fastmath``), so that
a 10 s run at 5 kHz costs milliseconds instead of a third of a second and a
batch of scenarios runs on all cores (``numba.prange``). It reproduces the
Python loop operation by operation — the fused sub-step of
:class:`frictionlib.plant.Plant` for symmetric LuGre with δ = 2, the generic
``_frozen_step`` otherwise, the encoder floor, the DAC comparison, the
velocity estimator and each controller's ``update`` — so the two engines give
the same encoder counts and DAC codes and positions equal to the last bit
(``tests/test_engine.py`` checks |Δx| ≤ 1e-12 m on a matrix of controllers,
sensing, references and model mismatch, and finds the records bit-identical).
Users never call it directly:
:func:`frictionlib.simulate` (``engine="auto" | "python" | "compiled"``) and
:func:`frictionlib.simulate_batch` do.

What the kernel covers
----------------------
- controllers: the classes of :mod:`frictionlib.controllers` that define
  ``_engine_spec`` themselves (PD, PID, C-O-A-L, dynamic feedback with every
  option: observer sign, Euler or exact observer, velocity cut-off, their own
  friction model and cart);
- sensing: encoder counts and phase or exact position, DAC bits or plain
  saturation, velocity every N cycles, filter (corrected or printed form, at
  each estimate or every cycle), exact velocity;
- any reference: it is sampled once before the loop into arrays (x_d, ẋ_d, ẍ_d);
- :class:`~frictionlib.simulation.OpenLoop` (``simulate_open_loop``, the
  identification's output-error fits): its voltage u(t) is sampled at every
  control time before the loop, by the same calls the Python loop makes;
- a :class:`~frictionlib.simulation.ConstantForce` as ``external_force`` (the
  identification's force offset), added to K u as the Python loop adds it;
- plant: symmetric or directional LuGre with any δ, the sub-step rule of
  :meth:`Plant.substeps_for`, the same divergence bounds; the kernel returns an
  error code with the time and state and Python raises the same
  :class:`~frictionlib.simulation.SimulationError` as the Python loop;
- the models after LuGre (:mod:`frictionlib.plant_models`): the
  elasto-plastic plant (LuGre's exact frozen step with α(z, v) p(v)) and the
  GMS plant (its N block deflections in the scenario state after the eight
  scalars, one record row per block after :data:`REC_ROWS`), each with the
  event refinement of its Python plant — the recursive halving of a sub-step
  that contradicts its frozen regime becomes a stack of pending sub-step
  lengths, which visits the same sub-steps in the same order.

Not covered (``engine="auto"`` then runs the Python loop): a learner's own
controller (or a subclass of a built-in one that does not define
``_engine_spec`` itself), an ``external_force`` other than a
:class:`~frictionlib.simulation.ConstantForce`, a custom ``plant``, friction
models or carts other than exactly :class:`LuGre`, :class:`DirectionalLuGre`,
:class:`ElastoPlastic`, :class:`GMS` and :class:`Cart` (a subclass may change
what its plant computes).

The kernel is resumable: :func:`run_chunk` advances one scenario from sample
k0 to k1 with its whole state in arrays (``st``: plant, measurement and
estimator; ``cs``: the controller's), and keeps
every ``record_every``-th sample at record index ``k // record_every −
rec_offset``. :func:`frictionlib.simulate` runs it in chunks of about 0.25 s of
wall time, so a KeyboardInterrupt (the notebook's stop button) is delivered
between chunks; a caller streaming a long record to disk can pass a small
record buffer and ``rec_offset`` per chunk.

Adding a built-in controller to both engines
--------------------------------------------
1. Write the class in :mod:`frictionlib.controllers` with ``reset(dt)`` and
   ``update(t, x_meas, v_est, ref)`` as usual: this is the Python engine and
   the reference. Give it a test in ``tests/test_controllers.py``.
2. Give the class its own ``_engine_spec(self)`` (called after ``reset``) that
   returns ``(kind, params, state)``: ``kind`` a new name (e.g. ``"pid_aw"``),
   ``params`` a sequence of floats (gains and every constant ``reset`` derived:
   1/K, dt, model m, …; a controller with a friction model appends
   ``model_vector(self._plant_model)``, see ``COAL``), and ``state`` the
   names of the float attributes that ``update`` changes (e.g.
   ``("integral",)``): the engine reads them before the run and writes the
   final values back after it, as the Python loop leaves them.
3. Here: add the name to :data:`KINDS` with the next integer code, write an
   ``@_jit()`` function (numba's ``njit(cache=True)``) ``_<name>_update(cp, cs,
   t, x_meas, v_est, xd, vd, ad)`` that does exactly what ``update`` does, in the same order of
   operations (``cp`` the params, ``cs`` the state in the order of ``state``;
   write the new state into ``cs``) and returns ``(u_cmd, z_hat)`` (z_hat NaN
   if the controller has no ``z_hat`` attribute), and add one ``elif`` for
   the code in :func:`_controller_update`. If the controller's state has more
   than :data:`MAX_CTRL_STATE` entries, raise that constant.
4. Add the class to the matrix of ``tests/test_engine.py`` (``CONTROLLERS``):
   both engines must agree to 1e-12 m with identical encoder counts and DAC
   codes. Helpers for p(v) of a model (:func:`_rates`) and the observer
   update (:func:`_observer_step`) are here to reuse.

Compilation and the disk cache
------------------------------
Importing :mod:`frictionlib` imports neither numba nor this module, and
importing this module compiles nothing (``tests/test_engine.py`` checks both
in a fresh process). The first call of a kernel compiles it — seconds, cold;
``benchmarks/run.py`` reports the figure — and numba stores the machine code
(``cache=True``) in ``frictionlib/__pycache__/`` next to this file (files
``engine.<function>-<line>.py311.nbi`` / ``.nbc``), or under
``$NUMBA_CACHE_DIR`` if that variable is set. Later processes load it from
there (a fraction of a second). Editing this file invalidates the cache
(numba keys it on the source file's content).

A read-only install (the package folder not writable): numba silently uses
its per-user folder instead, ``$XDG_CACHE_HOME/numba/`` (default
``~/.cache/numba/``), in a sub-folder named after the package folder. If no
folder at all is writable, numba refuses ``cache=True``; this module then
compiles without a disk cache, so every process pays the compile time, and
the first run warns once (:class:`~frictionlib.simulation.EngineWarning`) to
set ``NUMBA_CACHE_DIR``. Both cases are tested
(``tests/test_engine.py::test_read_only_install``).

numba is optional: :func:`available` says whether it can be imported; without
it this module still imports (the kernels are then plain Python functions that
nothing calls) and :mod:`frictionlib.simulation` runs the Python loop.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ..plant_models import ALPHA_JUMP, EVENT_STEP, VELOCITY_FLUSH
from .contract import (
    BAD_VOLTAGE,
    DIVERGED,
    ERR_LEN,
    INSTALL_HINT,
    OK,
    POSITION_BOUND,
    REC_ROWS,
    VELOCITY_BOUND,
    EngineWarning,
    SimulationError,
    _bad_voltage,
    _divergence,
)
from ..plant import model_vector
from .memory import segments

try:  # numba is optional (pip install frictionlib[fast]); nothing is compiled at import
    import numba
    from numba import njit, prange
except ImportError:  # pragma: no cover - exercised in a subprocess by tests/test_engine.py
    numba = None
    njit = None
    prange = range

#: Why numba could not cache a kernel on disk (no writable folder), if it could not.
CACHE_PROBLEMS = []


def _jit(parallel=False):
    """``numba.njit(cache=True, error_model="numpy")``, lazily compiled on first call.

    ``error_model="numpy"`` only drops numba's zero-division checks (every
    division of the loop has a nonzero divisor). If numba finds no writable
    cache folder at all it refuses ``cache=True`` at decoration time; the
    kernel is then compiled without a disk cache (and :func:`run_scenarios`
    says so once). Without numba the function stays plain Python (unused).
    """
    def decorate(fn):
        if njit is None:
            return fn
        try:
            return njit(cache=True, parallel=parallel, error_model="numpy")(fn)
        except RuntimeError as exc:  # "cannot cache function ...: no locator available"
            CACHE_PROBLEMS.append(str(exc))
            return njit(cache=False, parallel=parallel, error_model="numpy")(fn)
    return decorate

__all__ = ["available", "KINDS", "MAX_CTRL_STATE", "unsupported_reason", "controller_spec",
           "model_vector", "plant_vector", "sensing_vector", "run_chunk", "run_batch_chunk",
           "Scenario", "run_scenarios", "compiled_signatures", "INSTALL_HINT"]


#: Controller kind name → integer code dispatched by :func:`_controller_update`.
KINDS = {"pd": 0, "pid": 1, "coal": 2, "dynamic_feedback": 3,
         # the benchmark's controllers (issue 14): AntiWindupPID, FeedforwardPD, ADRC
         "pid_aw": 4, "feedforward_pd": 5, "adrc": 6,
         # simulate.OpenLoop: plays its voltage, sampled at every control time before the run
         # (run_scenarios: ``played``); run_chunk reads it instead of calling an update
         "open_loop": 7}
_OPEN_LOOP = 7
#: Length of the per-scenario controller state array.
MAX_CTRL_STATE = 4


# The Taylor limit of plant._expm_coeffs_scalar.
_TAYLOR_LIMIT = 1e-8

# Friction vector layout (model_vector): mode (0 fused δ = 2 symmetric, 1 generic symmetric,
# 2 generic directional), quadratic flag, σ0, σ1, then per direction (pos at 4, neg at 10):
# Fc, Fs − Fc, vs, 1/vs, σ2, δ.
_FV_LEN = 16
# Plant vector: friction vector, then inv_m, m (= 1/inv_m as the fused path computes it),
# a11 = −(σ1 + σ2)/m, σ0/m, σ1/m, σ2/m (fused constants), K [N/V], sub-steps, h [s], then
# has a constant external force (simulate.ConstantForce), its value [N].
_PV_LEN = _FV_LEN + 11
# The models after LuGre (plant_models) put their mode in pv[0] and their constants after
# _PV_LEN. Elasto-plastic: the friction vector is that of its LuGre twin (the exact frozen step
# uses its σ0, σ1), then σ0, σ1, σ2, F_C, F_S − F_C, v_s, δ, z_ba, the |z| bound of the event
# test. GMS: N, F_C, F_S − F_C, 1/v_s, δ, C, σ2, 1 − slip tolerance, then (k_i, α_i/k_i, c_i)
# per block; its N deflections live in the scenario state after _ST_LEN.
_MODE_EP, _MODE_GMS = 3.0, 4.0
_GMS_BLOCKS = _PV_LEN + 8
# Scenario state: x, v, z, x_meas, v_est, estimator x_last, value, raw (then GMS blocks).
_ST_LEN = 8
# Depth of the event refinement's stack of pending sub-step lengths: each halving adds one, so
# 64 covers a sub-step of 2⁶² EVENT_STEP.
_EVENT_STACK = 64
# Sensing vector: has_encoder, res, 1/res, phase, has_dac, step, 1/step, lo, hi, u_max,
# exact_velocity, every, dt_est, has_filter, a·δt_f, printed, filter every cycle.
_SV_LEN = 17


def available():
    """True if numba can be imported (the compiled engine can run)."""
    return numba is not None


# -- Python side: pack the pieces into float vectors ---------------------------------------------

def plant_vector(plant, cart, dt, external_force=None):
    """Constants of the plant integrator for one scenario (see ``_PV_LEN``).

    ``external_force`` is None or a :class:`~frictionlib.simulation.ConstantForce`
    (added to K u as the Python loop adds it).

    ``plant`` is a :class:`~frictionlib.plant.Plant`, an
    :class:`~frictionlib.plant_models.ElastoPlasticPlant` or a
    :class:`~frictionlib.plant_models.GMSPlant` (what
    :func:`~frictionlib.plant_models.make_plant` builds); the constants are read
    from the plant object itself, so that the kernel computes with the very
    floats the Python plant does.
    """
    from ..plant_models import ElastoPlasticPlant, GMSPlant
    inv_m = plant.inv_m
    n_sub = plant.substeps_for(dt)
    tail = [cart.K, float(n_sub), dt / n_sub]
    tail += [0.0, 0.0] if external_force is None else [1.0, float(external_force.force)]
    if isinstance(plant, GMSPlant):
        vec = [_MODE_GMS] + [0.0] * (_FV_LEN - 1) + [inv_m, 1.0 / inv_m] + [0.0] * 4 + tail
        vec += [float(len(plant._blocks)), plant._Fc, plant._dF, plant._inv_vs, plant._delta,
                plant._C, plant._s2, plant._keep]
        for block in plant._blocks:
            vec += list(block)
        return np.array(vec, dtype=np.float64)
    if isinstance(plant, ElastoPlasticPlant):
        vec = [_MODE_EP] + model_vector(plant._base)[1:] + [inv_m, 1.0 / inv_m] + [0.0] * 4
        vec += tail + [plant._s0, plant._s1, plant._s2, plant._Fc, plant._dF, plant._vs,
                       plant._delta, plant._z_ba, plant._z_bound]
        return np.array(vec, dtype=np.float64)
    c = plant.c
    s0, s1, s2 = c["sigma0"], c["sigma1"], c["sigma2_pos"]
    vec = model_vector(plant) + [inv_m, 1.0 / inv_m, -(s1 + s2) * inv_m, s0 * inv_m,
                                 s1 * inv_m, s2 * inv_m] + tail
    return np.array(vec, dtype=np.float64)


def n_blocks(pv):
    """Number of GMS block deflections a plant vector's scenario carries (0: one scalar z)."""
    return int(pv[_PV_LEN]) if pv[0] == _MODE_GMS else 0


def sensing_vector(sensing, cart, dt):
    """Constants of encoder, DAC and velocity estimator (see ``_SV_LEN``)."""
    res = sensing.resolution
    vec = [0.0, 0.0, 0.0, 0.0] if res is None else [1.0, res, 1.0 / res, sensing.encoder_phase]
    if sensing.dac_bits is None:
        vec += [0.0, 0.0, 0.0, 0.0, 0.0]
    else:
        bits = sensing.dac_bits
        step = 2.0 * cart.u_max / 2 ** bits
        vec += [1.0, step, 1.0 / step, float(-(2 ** (bits - 1))), float(2 ** (bits - 1) - 1)]
    every = sensing.velocity_every
    dt_est = every * dt
    # VelocityEstimator: the filter steps at each estimate (N δt) or at every cycle (δt) on
    # the held raw estimate (``filter_placement``, absent from older Sensing: "estimate").
    every_cycle = (getattr(sensing, "filter_placement", "estimate") == "every_cycle"
                   and sensing.filter_a is not None and every > 1)
    step = dt if every_cycle else dt_est
    a_dt = 0.0 if sensing.filter_a is None else sensing.filter_a * step
    vec += [cart.u_max, float(sensing.exact_velocity), float(every), dt_est,
            float(sensing.filter_a is not None), a_dt, float(sensing.filter_form == "printed"),
            float(every_cycle)]
    return np.array(vec, dtype=np.float64)


def unsupported_reason(controller):
    """Why ``controller`` cannot run in the kernel, or None if it can.

    The rule is :func:`frictionlib.simulate`'s (one statement of it): the class
    itself defines ``_engine_spec`` and the instance replaces none of
    ``reset``, ``update``, ``_engine_spec``.
    """
    from ..params import Cart, LuGre
    from .kinds import kernel_blockers
    reasons = kernel_blockers(controller, Cart(), LuGre())
    return "; ".join(reasons) if reasons else None


def controller_spec(controller):
    """(kind code, params array, state attribute names, initial state) after ``reset``."""
    kind, params, state = controller._engine_spec()
    if kind not in KINDS:
        raise ValueError(f"{type(controller).__name__}._engine_spec: unknown kind {kind!r} "
                         f"(known: {', '.join(KINDS)}; see the recipe in frictionlib.simulation.kernel)")
    if len(state) > MAX_CTRL_STATE:
        raise ValueError(f"{type(controller).__name__}: {len(state)} state values, the engine "
                         f"holds {MAX_CTRL_STATE} (raise engine.MAX_CTRL_STATE)")
    cs = np.zeros(MAX_CTRL_STATE)
    for i, name in enumerate(state):
        cs[i] = float(getattr(controller, name))
    return KINDS[kind], np.asarray(params, dtype=np.float64), tuple(state), cs


# -- the kernel: plant --------------------------------------------------------------------------

@_jit()
def _expm_coeffs(s, q, h):
    """c0, c1 with exp(M h) = c0 I + c1 M (plant._expm_coeffs_scalar, same branches)."""
    qh2 = q * h * h
    if -_TAYLOR_LIMIT < qh2 < _TAYLOR_LIMIT:
        e = math.exp(s * h)
        c1 = e * h * (1.0 + qh2 / 6.0)
        return e * (1.0 + 0.5 * qh2) - s * c1, c1
    if q > 0.0:
        r = math.sqrt(q)
        e1 = math.exp((s + r) * h)
        e2 = math.exp((s - r) * h)
        c1 = (e1 - e2) / (2.0 * r)
        return 0.5 * (e1 + e2) - s * c1, c1
    w = math.sqrt(-q)
    e = math.exp(s * h)
    c1 = e * math.sin(w * h) / w
    return e * math.cos(w * h) - s * c1, c1


@_jit()
def _rates(fv, v):
    """p(v) [1/s] and σ2 [N·s/m] of a model vector (Plant.rates or the fused rates)."""
    mode = fv[0]
    if mode == 0.0:
        r = v * fv[7]
        return abs(v) * fv[2] / (fv[4] + fv[5] * math.exp(-r * r)), fv[8]
    o = 4 if (mode == 1.0 or v >= 0.0) else 10
    ratio = v / fv[o + 2]
    if fv[1] != 0.0:
        shape = ratio * ratio
    else:
        shape = abs(ratio) ** fv[o + 5]
    return abs(v) * fv[2] / (fv[o] + fv[o + 1] * math.exp(-shape)), fv[o + 4]


@_jit()
def _substep_fused(pv, x, v, z, f, h):
    """Plant._fused_scalar's substep: symmetric LuGre, δ = 2, constants folded."""
    s0, s2 = pv[2], pv[8]
    Fc, dF, inv_vs = pv[4], pv[5], pv[7]
    inv_m, m, a11, s0m, s1m, s2m = (pv[_FV_LEN], pv[_FV_LEN + 1], pv[_FV_LEN + 2],
                                    pv[_FV_LEN + 3], pv[_FV_LEN + 4], pv[_FV_LEN + 5])
    r = v * inv_vs
    p = abs(v) * s0 / (Fc + dF * math.exp(-r * r))
    v_mid = v + 0.5 * h * (f * inv_m - s0m * z - s1m * (v - p * z) - s2m * v)
    r = v_mid * inv_vs
    p = abs(v_mid) * s0 / (Fc + dF * math.exp(-r * r))
    a12 = s1m * p - s0m
    stiffness = s0 + s2 * p
    half_diff = 0.5 * (a11 + p)
    c0, c1 = _expm_coeffs(0.5 * (a11 - p), half_diff * half_diff + a12, h)
    z_eq = f / stiffness
    v_eq = p * z_eq
    dv = v - v_eq
    dz = z - z_eq
    dv_h = c0 * dv + c1 * (a11 * dv + a12 * dz)
    dz_h = c0 * dz + c1 * (dv - p * dz)
    return (x + v_eq * h + (-p * (dv_h - dv) - a12 * (dz_h - dz)) * m / stiffness,
            v_eq + dv_h, z_eq + dz_h)


@_jit()
def _frozen_step(s0, s1, inv_m, x, v, z, f, h, p, s2):
    """Plant._frozen_step: the exact step of length h with p and σ2 frozen."""
    a11 = -(s1 + s2) * inv_m
    a12 = -(s0 - s1 * p) * inv_m
    a22 = -p
    det = (s0 + s2 * p) * inv_m
    half_diff = 0.5 * (a11 - a22)
    c0, c1 = _expm_coeffs(0.5 * (a11 + a22), half_diff * half_diff + a12, h)
    z_eq = f * inv_m / det
    v_eq = p * z_eq
    dv = v - v_eq
    dz = z - z_eq
    dv_h = c0 * dv + c1 * (a11 * dv + a12 * dz)
    dz_h = c0 * dz + c1 * (dv + a22 * dz)
    x_h = x + v_eq * h + (a22 * (dv_h - dv) - a12 * (dz_h - dz)) / det
    return x_h, v_eq + dv_h, z_eq + dz_h


@_jit()
def _substep_generic(pv, x, v, z, f, h):
    """Plant.substep → Plant.acceleration, Plant.rates, Plant._frozen_step."""
    s0, s1, inv_m = pv[2], pv[3], pv[_FV_LEN]
    p, s2 = _rates(pv, v)
    v_mid = v + 0.5 * h * ((f - s0 * z - s1 * (v - p * z) - s2 * v) * inv_m)
    p, s2 = _rates(pv, v_mid)
    return _frozen_step(s0, s1, inv_m, x, v, z, f, h, p, s2)


# -- the elasto-plastic plant (plant_models.ElastoPlasticPlant, the same arithmetic) -----------

@_jit()
def _ep_rates(pv, v, z):
    """ElastoPlasticPlant.rates, α(z, v) p(v) [1/s], and its α (ElastoPlasticPlant.alpha).

    The Python plant's ``alpha`` calls ``rates`` again and recomputes g; the
    kernel returns the α of the same p and g instead (the same floats, two
    exponentials fewer).
    """
    o = _PV_LEN
    if v == 0.0 or z * v <= 0.0:
        return 0.0, 0.0
    g = (pv[o + 3] + pv[o + 4] * math.exp(-abs(v / pv[o + 5]) ** pv[o + 6])) / pv[o]
    p = abs(v) / g
    a = abs(z)
    z_ba = pv[o + 7]
    if a <= z_ba:
        return 0.0, 0.0
    if a < g:
        p = p * (0.5 + 0.5 * math.sin(math.pi * (a - 0.5 * (g + z_ba)) / (g - z_ba)))
    return p, p * g / abs(v)


@_jit()
def _ep_substep(pv, x, v, z, f, h, stack):
    """ElastoPlasticPlant.substep, its recursive halving as a stack of pending lengths.

    The recursion does the first half (itself perhaps halved again) and then the
    second from where the first ended; popping the top of a stack of lengths
    visits the same sub-steps in the same order.
    """
    o = _PV_LEN
    s0, s1, s2, inv_m, z_bound = pv[o], pv[o + 1], pv[o + 2], pv[_FV_LEN], pv[o + 8]
    stack[0] = h
    top = 1
    while top > 0:
        top -= 1
        h = stack[top]
        p, _ = _ep_rates(pv, v, z)
        zdot = v - p * z
        v_mid = v + 0.5 * h * (f - s0 * z - s1 * zdot - s2 * v) * inv_m
        z_mid = z + 0.5 * h * zdot
        p_mid, a_mid = _ep_rates(pv, v_mid, z_mid)
        x1, v1, z1 = _frozen_step(pv[2], pv[3], inv_m, x, v, z, f, h, p_mid, s2)
        if h > 2.0 * EVENT_STEP and (v * v_mid < 0.0
                                     or abs(_ep_rates(pv, v1, z1)[1] - a_mid) > ALPHA_JUMP
                                     or abs(z1) > max(abs(z), z_bound)):
            stack[top] = 0.5 * h
            stack[top + 1] = 0.5 * h
            top += 2
        else:
            x, v, z = x1, v1, z1
    return x, v, z


# -- the GMS plant (plant_models.GMSPlant, the same arithmetic) ---------------------------------

@_jit()
def _gms_s(pv, v):
    """The Stribeck curve s(v) [N] of GMSPlant._frozen."""
    o = _PV_LEN
    r = abs(v * pv[o + 3])
    delta = pv[o + 4]
    return pv[o + 1] + pv[o + 2] * math.exp(-(r * r if delta == 2.0 else r ** delta))


@_jit()
def _gms_frozen(pv, x, v, z, f, h, new, mode):
    """GMSPlant._frozen: the step with modes, s and sgn frozen; the new deflections go to
    ``new``; returns (x, v, sign the held forces assumed (0: none), v_mid)."""
    o = _PV_LEN
    nb = int(pv[o])
    C, s2, keep, inv_m = pv[o + 5], pv[o + 6], pv[o + 7], pv[_FV_LEN]
    s = _gms_s(pv, v)
    sg = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
    F = s2 * v
    for i in range(nb):
        k, ak, c = pv[_GMS_BLOCKS + 3 * i], pv[_GMS_BLOCKS + 3 * i + 1], pv[_GMS_BLOCKS + 3 * i + 2]
        zi = z[i]
        if sg * zi >= ak * s * keep:
            F += k * zi + c * C * (ak * sg - zi / s)
        else:
            F += k * zi + c * v
    v_mid = v + 0.5 * h * (f - F) * inv_m
    s = _gms_s(pv, v_mid)
    sg = 1.0 if v_mid > 0.0 else (-1.0 if v_mid < 0.0 else 0.0)
    rate_h = C / s * h
    decay = math.exp(-rate_h)
    mean = -math.expm1(-rate_h) / rate_h
    reach = abs(v_mid) * h
    inv_h = 1.0 / h
    K = W = F_held = 0.0
    D = s2
    n_stuck = 0
    for i in range(nb):
        k, ak, c = pv[_GMS_BLOCKS + 3 * i], pv[_GMS_BLOCKS + 3 * i + 1], pv[_GMS_BLOCKS + 3 * i + 2]
        zi = z[i]
        ahead = sg * zi
        limit = ak * s
        if ahead * keep > limit:                              # relaxing
            z_eq = sg * limit
            z_h = z_eq + (zi - z_eq) * decay
            F_held += k * (z_eq + (zi - z_eq) * mean) + c * (z_h - zi) * inv_h
            new[i] = z_h
            mode[i] = 0.0
        elif sg != 0.0 and ahead + reach >= limit * keep:     # riding
            z_h = sg * limit
            F_held += 0.5 * k * (zi + z_h) + c * (z_h - zi) * inv_h
            mode[i] = 1.0
        else:                                                 # sticking
            K += k
            D += c
            W += k * zi
            mode[i] = 2.0
            n_stuck += 1
    drive = f - F_held
    if K > 0.0:
        half_trace = -0.5 * D * inv_m
        c0, c1 = _expm_coeffs(half_trace, half_trace * half_trace - K * inv_m, h)
        dW = W - drive
        v_h = c0 * v + c1 * (-D * inv_m * v - inv_m * dW)
        dx = (c1 * K * v + (c0 - 1.0) * dW) / K
    elif D > 0.0:
        v_eq = drive / D
        lam = D * inv_m
        v_h = v_eq + (v - v_eq) * math.exp(-lam * h)
        dx = v_eq * h + (v - v_eq) * (-math.expm1(-lam * h)) / lam
    else:
        acc = drive * inv_m
        v_h = v + acc * h
        dx = v * h + 0.5 * acc * h * h
    if -VELOCITY_FLUSH < v_h < VELOCITY_FLUSH:
        v_h = 0.0
    s_end = _gms_s(pv, v_h)
    for i in range(nb):
        ak = pv[_GMS_BLOCKS + 3 * i + 1]
        if mode[i] == 1.0:
            new[i] = sg * ak * s_end
        elif mode[i] == 2.0:
            zi = z[i] + dx
            limit = ak * s_end
            if dx > 0.0 and zi > limit:
                zi = limit
            elif dx < 0.0 and zi < -limit:
                zi = -limit
            new[i] = zi
    return x + dx, v_h, (sg if n_stuck < nb else 0.0), v_mid


@_jit()
def _gms_substep(pv, x, v, z, f, h, new, mode, stack):
    """GMSPlant.substep (z advanced in place), its halving as in :func:`_ep_substep`."""
    nb = int(pv[_PV_LEN])
    stack[0] = h
    top = 1
    while top > 0:
        top -= 1
        h = stack[top]
        x1, v1, sg, v_mid = _gms_frozen(pv, x, v, z, f, h, new, mode)
        if h > 2.0 * EVENT_STEP and (v * v_mid < 0.0 or (sg != 0.0 and v1 * sg < 0.0)):
            stack[top] = 0.5 * h
            stack[top + 1] = 0.5 * h
            top += 2
        else:
            x, v = x1, v1
            for i in range(nb):
                z[i] = new[i]
    return x, v


@_jit()
def _largest(z):
    """max |z_i| as np.abs(z).max() gives it (NaN if any entry is NaN)."""
    m = 0.0
    for zi in z:
        a = abs(zi)
        if a > m or a != a:
            m = a
            if a != a:
                break
    return m


@_jit()
def _plant_step(pv, x, v, z, f, zb, new, mode, stack):
    """The plant's step over one control period: n equal sub-steps of h (from the plant
    vector). GMS advances its blocks ``zb`` in place and returns max |z_i| as z (what the
    divergence test bounds)."""
    n_sub = int(pv[_FV_LEN + 7])
    h = pv[_FV_LEN + 8]
    mode_ = pv[0]
    if mode_ == 0.0:
        for _ in range(n_sub):
            x, v, z = _substep_fused(pv, x, v, z, f, h)
    elif mode_ == _MODE_GMS:
        for _ in range(n_sub):
            x, v = _gms_substep(pv, x, v, zb, f, h, new, mode, stack)
        z = _largest(zb)
    elif mode_ == _MODE_EP:
        for _ in range(n_sub):
            x, v, z = _ep_substep(pv, x, v, z, f, h, stack)
    else:
        for _ in range(n_sub):
            x, v, z = _substep_generic(pv, x, v, z, f, h)
    return x, v, z


# -- the kernel: controllers --------------------------------------------------------------------

@_jit()
def _observer_step(z_hat, drive, p, dt, exact):
    """controllers.observer_step for floats."""
    rate = drive - p * z_hat
    if not exact:
        return z_hat + dt * rate
    x = p * dt
    if x < 1e-8:
        phi = 1.0 - 0.5 * x
    else:
        phi = -math.expm1(-x) / x
    return z_hat + dt * rate * phi


@_jit()
def _pd_update(cp, cs, t, x_meas, v_est, xd, vd, ad):
    """PD.update; cp = (k1, k2, 1/K)."""
    return (-cp[0] * (x_meas - xd) - cp[1] * (v_est - vd)) * cp[2], np.nan


@_jit()
def _pid_update(cp, cs, t, x_meas, v_est, xd, vd, ad):
    """PID.update; cp = (kp, ki, kd, dt, 1/K), cs = (integral,)."""
    e = x_meas - xd
    cs[0] += e * cp[3]
    return (-cp[0] * e - cp[1] * cs[0] - cp[2] * (v_est - vd)) * cp[4], np.nan


# Observer controllers: cp starts with (cutoff, dt, exact, σ0, σ1, m, 1/K), then their gains,
# then the model vector at _OBS_MODEL; cs = (ẑ for the next sample, ẑ of this sample).
_OBS_GAINS = 7


@_jit()
def _model_terms(cp, model_at, cs, v):
    """_ObserverController._model_terms: p, σ2 of the model and ẑ (cut-off clamp)."""
    p, s2 = _rates(cp[model_at:], v)
    if abs(v) > cp[0]:
        return p, s2, v / p
    return p, s2, cs[0]


@_jit()
def _coal_update(cp, cs, t, x_meas, v_est, xd, vd, ad):
    """COAL.update; gains (k1, k2, k) at _OBS_GAINS."""
    g = _OBS_GAINS
    k1, k2, k = cp[g], cp[g + 1], cp[g + 2]
    e = x_meas - xd
    e_dot = v_est - vd
    p, s2, z_hat = _model_terms(cp, g + 3, cs, v_est)
    drive = v_est - k * e
    z_dot = drive - p * z_hat
    F_hat = cp[3] * z_hat + cp[4] * z_dot + s2 * v_est
    cs[1] = z_hat
    cs[0] = _observer_step(z_hat, drive, p, cp[1], cp[2] != 0.0)
    return (-k1 * e - k2 * e_dot + F_hat + cp[5] * ad) * cp[6], z_hat


@_jit()
def _dynamic_feedback_update(cp, cs, t, x_meas, v_est, xd, vd, ad):
    """DynamicFeedback.update; gains (α, β, q_e1, q_e2, q_sign) at _OBS_GAINS."""
    g = _OBS_GAINS
    alpha, beta, q_e1, q_e2, q_sign = cp[g], cp[g + 1], cp[g + 2], cp[g + 3], cp[g + 4]
    s0, s1 = cp[3], cp[4]
    e1 = x_meas - xd
    e2 = v_est - vd
    p, s2, z_hat = _model_terms(cp, g + 5, cs, v_est)
    u_nom = (alpha * e1 + beta * e2 + s0 * z_hat
             + s1 * (v_est - p * z_hat) + s2 * v_est + cp[5] * ad)
    cs[1] = z_hat
    drive = v_est + q_sign * ((-s0 + s1 * p) * (q_e1 * e1 + q_e2 * e2))
    cs[0] = _observer_step(z_hat, drive, p, cp[1], cp[2] != 0.0)
    return u_nom * cp[6], z_hat


# -- the benchmark's controllers (issue 14; frictionlib.controllers, after PID) -----------------

@_jit()
def _pid_aw_update(cp, cs, t, x_meas, v_est, xd, vd, ad):
    """AntiWindupPID.update; cp = (kp, ki, kd, dt, 1/K, |K| u_max), cs = (integral,)."""
    e = x_meas - xd
    f_pd = -cp[0] * e - cp[2] * (v_est - vd)
    i_next = cs[0] + e * cp[3]
    f_next = f_pd - cp[1] * i_next
    if (f_next > cp[5] and e < 0.0) or (f_next < -cp[5] and e > 0.0):
        return (f_pd - cp[1] * cs[0]) * cp[4], np.nan
    cs[0] = i_next
    return f_next * cp[4], np.nan


@_jit()
def _feedforward_pd_update(cp, cs, t, x_meas, v_est, xd, vd, ad):
    """FeedforwardPD.update; cp = (k1, k2, 1/K, m, dead band, estimated, stribeck, then per
    direction (pos at 7, neg at 13): F_C, F_S − F_C, 1/v_s, δ == 2, δ, σ2)."""
    f = -cp[0] * (x_meas - xd) - cp[1] * (v_est - vd)
    w = v_est if cp[5] != 0.0 else vd
    db = cp[4]
    ff = 0.0
    if w > db or w < -db:
        o = 7 if w > db else 13
        s = 1.0 if w > db else -1.0
        if cp[6] == 0.0:
            ff = s * cp[o]
        else:
            r = w * cp[o + 2]
            shape = r * r if cp[o + 3] != 0.0 else abs(r) ** cp[o + 4]
            ff = s * (cp[o] + cp[o + 1] * math.exp(-shape))
    f = f + ff
    s2 = cp[12] if vd >= 0.0 else cp[18]
    return (f + s2 * vd + cp[3] * ad) * cp[2], np.nan


@_jit()
def _adrc_update(cp, cs, t, x_meas, v_est, xd, vd, ad):
    """ADRC.update; cp = (dt, dt²/2, b0, 1/b0, kp, kd, u_max, L1, L2, L3),
    cs = (x̄, v̄, f̂, started)."""
    if cs[3] == 0.0:
        cs[0] = x_meas
        cs[1] = 0.0
        cs[2] = 0.0
        cs[3] = 1.0
    innov = x_meas - cs[0]
    x1 = cs[0] + cp[7] * innov
    x2 = cs[1] + cp[8] * innov
    x3 = cs[2] + cp[9] * innov
    u = (cp[4] * (xd - x1) + cp[5] * (vd - x2) + ad - x3) * cp[3]
    u_a = u if u < cp[6] else cp[6]
    u_a = u_a if u_a > -cp[6] else -cp[6]
    acc = x3 + cp[2] * u_a
    cs[0] = x1 + cp[0] * x2 + cp[1] * acc
    cs[1] = x2 + cp[0] * acc
    cs[2] = x3
    return u, np.nan


@_jit()
def _controller_update(kind, cp, cs, t, x_meas, v_est, xd, vd, ad):
    """Dispatch on the controller kind (KINDS): returns (u_cmd [V], ẑ [m] or NaN)."""
    if kind == 0:
        return _pd_update(cp, cs, t, x_meas, v_est, xd, vd, ad)
    elif kind == 1:
        return _pid_update(cp, cs, t, x_meas, v_est, xd, vd, ad)
    elif kind == 2:
        return _coal_update(cp, cs, t, x_meas, v_est, xd, vd, ad)
    elif kind == 3:
        return _dynamic_feedback_update(cp, cs, t, x_meas, v_est, xd, vd, ad)
    elif kind == 4:
        return _pid_aw_update(cp, cs, t, x_meas, v_est, xd, vd, ad)
    elif kind == 5:
        return _feedforward_pd_update(cp, cs, t, x_meas, v_est, xd, vd, ad)
    elif kind == 6:
        return _adrc_update(cp, cs, t, x_meas, v_est, xd, vd, ad)
    return np.nan, np.nan


# -- the kernel: sensing and the loop -----------------------------------------------------------

@_jit()
def _measure(sv, x):
    """Encoder: floor(x/res + phase)·res, or x itself."""
    if sv[0] == 0.0:
        return x
    return np.floor(x * sv[2] + sv[3]) * sv[1]


@_jit()
def _dac(sv, u):
    """sensing.dac (compare before floor) or saturate (no DAC)."""
    if sv[4] == 0.0:
        u_max = sv[9]
        lim = u if u < u_max else u_max
        return lim if lim > -u_max else -u_max
    step, lo, hi = sv[5], sv[7], sv[8]
    level = u * sv[6] + 0.5
    if level >= hi + 1.0:
        return hi * step
    if level < lo:
        return lo * step
    return np.floor(level) * step


@_jit()
def _estimate(sv, st, k, x_meas):
    """VelocityEstimator.update; st[5] = x_last, st[6] = value, st[7] = raw."""
    every = int(sv[11])
    if k % every:
        if sv[16] == 0.0:
            return st[6]
        raw = st[7]
    else:
        raw = (x_meas - st[5]) / sv[12]
        st[5] = x_meas
        st[7] = raw
    if sv[13] == 0.0:
        st[6] = raw
    elif sv[15] != 0.0:
        st[6] = raw + sv[14] * (raw - st[6])
    else:
        st[6] = st[6] + sv[14] * (raw - st[6])
    return st[6]


@_jit()
def run_chunk(k0, k1, times, xd, vd, ad, pv, sv, kind, cp, cs, st, z_bound, record_every,
              rec_offset, rec, err, played):
    """Advance one scenario over control samples k0 ≤ k < k1 (of len(times)).

    ``played`` holds the voltage of an open-loop scenario at each of ``times``
    (kind ``open_loop``; empty for the others).

    ``st`` = (x, v, z, x_meas, v_est, estimator x_last, value, raw, then the
    N block deflections of a GMS plant) is read and written; for GMS ``z``
    (st[2]) is max |z_i|, the value the divergence test bounds. ``cs`` is the
    controller state. Samples with k % record_every == 0 go to column
    k // record_every − rec_offset of ``rec`` (rows REC_ROWS, then a GMS
    plant's N deflections). Returns OK, DIVERGED (``err`` = t, x, v, z of the
    new state) or BAD_VOLTAGE (``err`` = t, x, v, z, u_cmd); ``err[5]`` is then
    the number of samples recorded in full before the failure (k of this
    call's ``times``) and ``st`` holds the state of the failing sample.
    """
    n = len(times)
    x, v, z = st[0], st[1], st[2]
    x_meas, v_est = st[3], st[4]
    K = pv[_FV_LEN + 6]
    has_force, force = pv[_FV_LEN + 9] != 0.0, pv[_FV_LEN + 10]
    exact_velocity = sv[10] != 0.0
    nb = int(pv[_PV_LEN]) if pv[0] == _MODE_GMS else 0
    zb = st[_ST_LEN:_ST_LEN + nb]
    new = np.empty(nb)
    mode = np.empty(nb)
    stack = np.empty(_EVENT_STACK)
    n_rows = len(REC_ROWS)
    for k in range(k0, k1):
        t = times[k]
        if k == 0:
            x_meas = _measure(sv, x)
            if exact_velocity:
                v_est = v
            else:
                v_est = 0.0
                st[5] = x_meas
                st[6] = v_est
                st[7] = v_est
        else:
            x_meas = _measure(sv, x)
            v_est = v if exact_velocity else _estimate(sv, st, k, x_meas)
        if kind == _OPEN_LOOP:
            u_cmd, z_hat = played[k], np.nan
        else:
            u_cmd, z_hat = _controller_update(kind, cp, cs, t, x_meas, v_est, xd[k], vd[k],
                                              ad[k])
        if not (-1e300 < u_cmd < 1e300):
            err[0], err[1], err[2], err[3], err[4], err[5] = t, x, v, z, u_cmd, k
            st[0], st[1], st[2], st[3], st[4] = x, v, z, x_meas, v_est
            return BAD_VOLTAGE
        u = _dac(sv, u_cmd)
        if k % record_every == 0:
            j = k // record_every - rec_offset
            rec[0, j] = x
            rec[1, j] = v
            rec[2, j] = z
            rec[3, j] = u
            rec[4, j] = u_cmd
            rec[5, j] = x_meas
            rec[6, j] = v_est
            rec[7, j] = z_hat
            for i in range(nb):
                rec[n_rows + i, j] = zb[i]
        if k + 1 < n:
            f = K * u + force if has_force else K * u
            x, v, z = _plant_step(pv, x, v, z, f, zb, new, mode, stack)
            if not (-POSITION_BOUND < x < POSITION_BOUND
                    and -VELOCITY_BOUND < v < VELOCITY_BOUND and -z_bound < z < z_bound):
                err[0], err[1], err[2], err[3], err[5] = times[k + 1], x, v, z, k + 1
                st[0], st[1], st[2], st[3], st[4] = x, v, z, x_meas, v_est
                return DIVERGED
    st[0], st[1], st[2], st[3], st[4] = x, v, z, x_meas, v_est
    return OK


@_jit(parallel=True)
def run_batch_chunk(k0, k1, times, xd, vd, ad, pv, sv, kinds, cp, cs, st, z_bound,
                    record_every, rec_offset, rec, err, status, played):
    """:func:`run_chunk` for every scenario i whose ``status[i]`` is OK, in parallel."""
    for i in prange(len(kinds)):
        if status[i] == OK:
            status[i] = run_chunk(k0, k1, times, xd, vd, ad, pv[i], sv[i], kinds[i], cp[i],
                                  cs[i], st[i], z_bound[i], record_every, rec_offset, rec[i],
                                  err[i], played[i])


# -- Python driver ------------------------------------------------------------------------------

class Scenario:
    """One run prepared for the kernel (all pieces packed into arrays)."""

    __slots__ = ("kind", "cp", "cs", "state_names", "controller", "pv", "sv", "st", "z_bound",
                 "n_blocks")

    def __init__(self, controller, plant, cart, sensing, dt, initial_state, z_bound,
                 external_force=None):
        self.controller = controller
        self.kind, self.cp, self.state_names, self.cs = controller_spec(controller)
        self.pv = plant_vector(plant, cart, dt, external_force)
        self.sv = sensing_vector(sensing, cart, dt)
        self.n_blocks = n_blocks(self.pv)
        x0, v0, z0 = initial_state
        blocks = []
        if self.n_blocks:  # GMS: z0 (a float or the N deflections) as the Python loop takes it
            from ..friction import initial_deflection
            blocks = initial_deflection(plant.friction, z0).tolist()
            z0 = float(np.abs(blocks).max())
        self.st = np.array([x0, v0, z0, 0.0, 0.0, 0.0, 0.0, 0.0] + blocks)
        self.z_bound = z_bound

    def played(self, times):
        """The open-loop voltage [V] at each of ``times`` (empty for a controller)."""
        if self.kind != _OPEN_LOOP:
            return np.empty(0)
        return self.controller.played(times)

    def blocks(self):
        """The GMS block deflections [m] of this scenario's state (where its run stopped)."""
        return np.array(self.st[_ST_LEN:_ST_LEN + self.n_blocks])

    def write_back(self, cs):
        """Leave the controller's state attributes as the Python loop would."""
        for i, name in enumerate(self.state_names):
            setattr(self.controller, name, float(cs[i]))


_told_cache = []


def _padded(vectors):
    """Vectors of different lengths as the rows of one array, zero-padded on the right."""
    out = np.zeros((len(vectors), max(len(v) for v in vectors)))
    for i, v in enumerate(vectors):
        out[i, :len(v)] = v
    return out

#: Wall time per chunk [s] between which Python runs (and a KeyboardInterrupt lands).
CHUNK_SECONDS = 0.25
_FIRST_CHUNK = 4096


def run_scenarios(scenarios, times, ref_arrays, record_every=1, progress=None, *, start=0,
                  stop=None):
    """Run prepared scenarios through the kernel in chunks of about :data:`CHUNK_SECONDS`.

    Returns ``(records, status, errors)``: records of shape
    (n_scenarios, len(REC_ROWS), n_rec), status codes, and error vectors.
    One scenario runs the serial kernel; several run the parallel one.

    ``start``/``stop`` run only the samples start ≤ k < stop of ``times``
    (records of those samples; ``stop`` default all), and each scenario's
    ``st``/``cs`` are left at the state reached, so that a further call resumes
    it (a streamed run, on arrays of the next samples: :mod:`frictionlib.simulation`).
    A KeyboardInterrupt between chunks is re-raised carrying ``engine_partial``
    = (records, status, errors, k), the records complete for samples before k.
    """
    if CACHE_PROBLEMS and not _told_cache:
        _told_cache.append(True)
        warnings.warn("numba found no writable folder for its cache, so the compiled engine "
                      "is compiled again in every process (seconds); set NUMBA_CACHE_DIR to "
                      f"a writable folder ({CACHE_PROBLEMS[0]})", EngineWarning, stacklevel=4)
    n = len(times)
    stop = n if stop is None else stop
    rec_first = -(-start // record_every)
    n_rec = -(-stop // record_every) - rec_first
    n_sc = len(scenarios)
    xd, vd, ad = (np.ascontiguousarray(a, dtype=np.float64) for a in ref_arrays)
    times = np.ascontiguousarray(times, dtype=np.float64)
    # Every column of a completed run is written by the kernel; a failed run's record is
    # discarded, so no fill is needed (a fill is a full pass over pages not yet touched).
    rec = np.empty((n_sc, len(REC_ROWS) + max(s.n_blocks for s in scenarios), n_rec))
    err = np.zeros((n_sc, ERR_LEN))
    status = np.zeros(n_sc, dtype=np.int64)
    cp, pv, st = (_padded([getattr(s, name) for s in scenarios]) for name in ("cp", "pv", "st"))
    played = _padded([s.played(times) for s in scenarios])
    sv = np.stack([s.sv for s in scenarios])
    cs = np.stack([s.cs for s in scenarios])
    z_bound = np.array([s.z_bound for s in scenarios], dtype=np.float64)
    kinds = np.array([s.kind for s in scenarios], dtype=np.int64)
    # The first chunk: at most _FIRST_CHUNK samples and about 2·10⁵ scenario-samples (a few
    # hundredths of a second), so that even a large batch returns to Python quickly.
    first = int(min(_FIRST_CHUNK, max(64, 200_000 // n_sc)))
    k0, chunk = start, first
    try:
        while k0 < stop:
            k1 = min(stop, k0 + chunk)
            began = time.perf_counter()
            if n_sc == 1:
                status[0] = run_chunk(k0, k1, times, xd, vd, ad, pv[0], sv[0], kinds[0], cp[0],
                                      cs[0], st[0], z_bound[0], record_every, rec_first,
                                      rec[0], err[0], played[0])
            else:
                run_batch_chunk(k0, k1, times, xd, vd, ad, pv, sv, kinds, cp, cs, st, z_bound,
                                record_every, rec_first, rec, err, status, played)
            elapsed = time.perf_counter() - began
            k0 = k1
            if progress is not None:
                progress(k0, stop, "samples")
            if (status != OK).all():
                break
            # Grow (or shrink) the chunk towards CHUNK_SECONDS of wall time; the first call may
            # include loading the compiled code, so never shrink below the first size.
            if elapsed > 0:
                chunk = int(min(max(chunk * CHUNK_SECONDS / elapsed, first), 64 * chunk))
            else:
                chunk *= 64
    except KeyboardInterrupt as interrupt:  # Ctrl-C lands between chunks: say how far we got
        interrupt.engine_partial = (rec, status, err, k0)
        raise
    for i, s in enumerate(scenarios):
        s.st, s.cs = st[i, :len(s.st)].copy(), cs[i].copy()
        s.write_back(cs[i])
    return rec, status, err


def compiled_signatures():
    """Number of compiled signatures of each kernel entry point (0 before first use)."""
    if numba is None:
        return {}
    return {"run_chunk": len(run_chunk.signatures),
            "run_batch_chunk": len(run_batch_chunk.signatures)}


# -- from the kernel's arrays to records and errors ------------------------------------------

def kernel_record(scenario, rec):
    """The record dict of one scenario from its rows of the kernel's record (views)."""
    r = dict(zip(REC_ROWS, rec))
    if scenario.n_blocks:  # GMS: one row per block after REC_ROWS, as (samples, N)
        rows = len(REC_ROWS)
        r["z"] = np.ascontiguousarray(rec[rows:rows + scenario.n_blocks].T)
    if not hasattr(scenario.controller, "z_hat"):
        r["z_hat"] = None
    return r


def kernel_records(scenarios, rec, status, err):
    """One record dict (views of ``rec``) or SimulationError per scenario of the kernel."""
    out = []
    for i, s in enumerate(scenarios):
        if status[i] == DIVERGED:
            t, x, v, z = (float(e) for e in err[i, :4])
            out.append(_divergence(t, x, v, z))
        elif status[i] == BAD_VOLTAGE:
            t, x, v, z, u_cmd = (float(e) for e in err[i, :5])
            if s.n_blocks:  # GMS: the loop's state holds the N deflections, as Python's does
                z = s.blocks()
            out.append(_bad_voltage(t, u_cmd, x, v, z, controller=s.controller))
        else:
            out.append(kernel_record(s, rec[i]))
    return out


def compiled_runs(scenarios, times, ref_arrays, record_every, progress=None):
    """Run :class:`Scenario` objects: one record dict (or SimulationError) per scenario.

    Ctrl-C (delivered between the kernel's chunks): the KeyboardInterrupt carries
    ``partial_records`` (the samples before it, per scenario) and ``samples_done``.
    """
    try:
        rec, status, err = run_scenarios(scenarios, times, ref_arrays, record_every,
                                                progress)
    except KeyboardInterrupt as interrupt:
        partial = getattr(interrupt, "engine_partial", None)
        if partial is not None:
            rec, status, err, done = partial
            interrupt.partial_records = kernel_records(
                scenarios, rec[:, :, :-(-done // record_every)], status, err)
            interrupt.samples_done = done
        raise
    return kernel_records(scenarios, rec, status, err)


def compiled_segments(scenario, sample, n, record_every, emit, length):
    """The kernel over samples 0 ≤ k < n segment by segment (a streamed run); see
    :func:`_python_segments` for ``sample``, ``emit`` and Ctrl-C."""
    align = math.lcm(record_every, int(scenario.sv[11]))  # sv[11]: the estimator's period
    done = 0  # samples whose record was emitted
    try:
        for begin, k0, k1, end in segments(n, length, align):
            times, refs = sample(begin, end)
            start, stop = k0 - begin, k1 - begin
            first = -(-start // record_every) * record_every
            try:
                rec, status, err = run_scenarios([scenario], times, refs, record_every,
                                                        start=start, stop=stop)
            except KeyboardInterrupt as interrupt:
                partial = getattr(interrupt, "engine_partial", None)
                if partial is not None and partial[1][0] == OK:
                    k = partial[3]
                    rows = max(0, -(-k // record_every) - first // record_every)
                    r = kernel_records([scenario], partial[0][:, :, :rows],
                                        partial[1], partial[2])[0]
                    emit(r, times[first:k:record_every],
                         tuple(a[first:k:record_every] for a in refs))
                    done = begin + k
                raise
            r = kernel_records([scenario], rec, status, err)[0]
            if isinstance(r, SimulationError):
                # the samples recorded before the failure are emitted (a stream keeps them)
                k = int(err[0, 5])
                rows = max(0, -(-k // record_every) - first // record_every)
                emit(kernel_record(scenario, rec[0, :, :rows]),
                     times[first:k:record_every], tuple(a[first:k:record_every] for a in refs))
                raise r
            emit(r, times[first:stop:record_every],
                 tuple(a[first:stop:record_every] for a in refs))
            done = k1
    except KeyboardInterrupt as interrupt:
        interrupt.samples_done = done
        raise


