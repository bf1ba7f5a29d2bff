"""One model, compiled: the numba kernels give the bits of their own plain-Python execution.

The plain execution is numba's ``.py_func`` of the same functions, with every compiled callee
(``_tip``, ``_eval_at``, ``surface_local``, ``cpython_hypot``, ...) replaced by its ``.py_func``
too, so nothing compiled takes part.  Also: the kernel's status codes become the documented
errors with the state untouched, the outputs' fast construction sets every field, and the
numba cache directory follows the content of the kernel sources (a stale cache cannot load).
"""
from __future__ import annotations

import dataclasses
import math
import sys

import numba
import numpy as np
import pytest

import hil.plant.contact_plant as cp
import hil.plant.jit as jit
import hil.plant.surface as surface_mod
from hil.plant.arm_dynamics import ArmParams, forward_kinematics, gravity_torque, jacobian
from hil.plant.contact_plant import (
    ContactPlant,
    FrictionParams,
    PlantOutputs,
    PlantState,
    SensorParams,
    SensorReading,
    initial_state_on_surface,
)
from hil.plant.sensor_imperfections import ImperfectionParams
from hil.plant.surface import CircleSurface, LineSurface, cpython_hypot, surface_local


def _compiled_functions():
    return [(m, name, obj) for m in (cp, surface_mod) for name, obj in vars(m).items()
            if isinstance(obj, numba.core.dispatcher.Dispatcher)]


@pytest.fixture
def plain_python(monkeypatch):
    """Within the test, the kernels' modules see the plain functions instead of the compiled ones."""
    found = _compiled_functions()
    assert {"_substeps", "_tip", "_eval_at", "_unpack", "surface_local", "cpython_hypot"} <= {n for _, n, _ in found}
    for module, name, dispatcher in found:
        monkeypatch.setattr(module, name, dispatcher.py_func)


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype=np.float64).tobytes()   # -0.0 != 0.0, NaN == NaN


def _torque_profile(plant: ContactPlant) -> list[np.ndarray]:
    """Press and slide with friction (both friction branches), pull away (lift-off), coast,
    push back (impact, re-contact), slide again: 400 periods of 1 ms."""
    o = plant.outputs()
    jac, g = jacobian(plant.arm, o.q), gravity_torque(plant.arm, o.q)
    n, t = o.normal, o.tangent
    profile = []
    for k in range(400):
        if k < 100:
            force = 12.0 * n - (0.5 if k < 40 else 6.0) * t          # stick, then slide
        elif k < 130:
            force = -20.0 * n                                        # pull away
        elif k < 160:
            force = 0.0 * n                                          # coast
        else:
            force = (20.0 + 5.0 * math.sin(0.05 * k)) * n + 4.0 * t  # impact, slide back
        profile.append(g - jac.T @ force)
    return profile


def test_compiled_kernel_is_bit_identical_to_its_python_execution(monkeypatch):
    arm, sensor = ArmParams(), SensorParams()
    circle = CircleSurface((0.5, 0.0), 0.3, "outside")
    state = initial_state_on_surface(arm, sensor, circle, (0.5, 0.3), 10.0, "up")
    plant = ContactPlant(arm, sensor, circle, state=state, friction=FrictionParams(0.2, 1e-3))
    profile = _torque_profile(plant)
    compiled = cp._substeps
    p, kind, nsub = plant._p, plant._kind, 10
    x_c, x_p = plant._xa.copy(), plant._xa.copy()
    out_c, out_p = np.empty_like(x_c), np.empty_like(x_p)
    act_c = act_p = plant._active
    for module, name, dispatcher in _compiled_functions():
        monkeypatch.setattr(module, name, dispatcher.py_func)
    seen = {"stick": 0, "slide": 0, "open": 0, "impact": 0}
    prev_open = False
    for tau in profile:
        t1, t2 = float(tau[0]), float(tau[1])
        rc = compiled(p, kind, t1, t2, nsub, x_c, out_c, act_c)
        rp = compiled.py_func(p, kind, t1, t2, nsub, x_p, out_p, act_p)
        assert rc[0] == rp[0] == cp.STEP_OK
        assert rc[1:3] == rp[1:3] and rc[5] == rp[5]
        assert _bits(np.array(rc[3:5])) == _bits(np.array(rp[3:5]))
        assert _bits(out_c) == _bits(out_p)
        x_c, out_c, x_p, out_p = out_c, x_c, out_p, x_p
        act_c, act_p = rc[2], rp[2]
        _, _, active, imp, fimp, nopen = rc
        assert 0 <= nopen <= nsub and (nopen > 0 or active)     # the last substep counts too
        if not active:
            seen["open"] += 1
        elif prev_open:
            seen["impact"] += imp > 0.0
        elif fimp != 0.0:
            seen["slide" if abs(fimp) == pytest.approx(0.2 * imp, rel=1e-12) else "stick"] += 1
        prev_open = not active
    # the trajectory exercised every branch of the contact law
    assert seen["stick"] > 10 and seen["slide"] > 10 and seen["open"] > 10 and seen["impact"] >= 1, seen


def test_the_plain_run_is_really_python(plain_python):
    assert not isinstance(cp._tip, numba.core.dispatcher.Dispatcher)
    assert not isinstance(surface_mod.cpython_hypot, numba.core.dispatcher.Dispatcher)


@pytest.mark.parametrize("surface", [CircleSurface((0.5, 0.0), 0.3, "outside"),
                                     CircleSurface((0.2, -0.1), 0.8, "inside"),
                                     LineSurface((0.1, 0.2), (1.0, 2.0))])
def test_surface_local_compiled_equals_plain(surface, rng):
    points = rng.uniform(-1.5, 1.5, size=(2000, 2)).tolist()
    if isinstance(surface, CircleSurface):
        points.append(list(surface.centre))                          # undefined normal: NaNs
    for px, py in points:
        got = surface_local(surface.kind, surface.params, px, py)
        want = surface_local.py_func(surface.kind, surface.params, px, py)
        assert _bits(np.array(got)) == _bits(np.array(want))
    assert math.isnan(surface_local(surface.kind, surface.params, *points[-1])[0]) == isinstance(surface, CircleSurface)


@pytest.mark.skipif(sys.version_info[:2] != (3, 11),
                    reason="cpython_hypot is CPython 3.11's algorithm (3.12 changed math.hypot)")
def test_cpython_hypot_is_cpythons_math_hypot(rng):
    special = [0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, 1e-310, 1e308, 3.0, 4.0]
    pairs = [(a, b) for a in special for b in special]
    scale = np.exp(rng.uniform(-30, 30, size=(20000, 2)))
    pairs += (rng.normal(size=(20000, 2)) * scale).tolist()
    for x, y in pairs:
        want = math.hypot(x, y)
        assert _bits(np.array([cpython_hypot(x, y)])) == _bits(np.array([want])), (x, y)
        assert _bits(np.array([cpython_hypot.py_func(x, y)])) == _bits(np.array([want])), (x, y)


def test_a_sensor_past_the_centre_of_curvature_is_refused_and_the_state_kept():
    arm = ArmParams()
    q = np.array([0.4, 0.6])
    tip = forward_kinematics(arm, q)
    small = CircleSurface((tip[0], tip[1] - 0.1), 0.05, "outside")   # tip 0.1 m from the centre
    state = PlantState(0.0, q, (0.0, 0.0), -0.2, 0.0)                 # 1 + eta k = 1 - 0.2/0.1 < 0
    plant = ContactPlant(arm, SensorParams(), small, state=state)
    with pytest.raises(FloatingPointError, match="centre of curvature.*check the torques"):
        plant.step((0.0, 0.0), 1e-3)
    assert np.array_equal(plant.state.x, state.x) and plant.time == 0.0


def test_a_tip_at_the_circle_centre_is_refused_and_the_state_kept(arm, sensor, circle, start_state):
    plant = ContactPlant(arm, sensor, circle, state=start_state)
    before = plant.state
    tip = forward_kinematics(arm, before.q)
    # no dynamics lands within 1e-9 m of a centre: move the kernel's circle centre onto the tip
    plant._p[cp._P_SURFACE:cp._P_SURFACE + 2] = tip
    with pytest.raises(FloatingPointError, match="circle centre"):
        plant.step(plant.holding_torque(), 1e-3)
    assert np.array_equal(plant.state.x, before.x) and np.array_equal(plant.state.xdot, before.xdot)


@pytest.mark.parametrize("imperfect", [False, True])
def test_outputs_and_readings_have_every_field_and_stay_frozen(plant, imperfect):
    if imperfect:
        plant.imperfections = type(plant.imperfections)(ImperfectionParams(encoder_counts_per_rev=4096))
    plant.step(plant.holding_torque(), 2e-3)
    for value, cls in ((plant.outputs(), PlantOutputs), (plant.measure(), SensorReading)):
        assert type(value) is cls
        assert set(vars(value)) == {f.name for f in dataclasses.fields(cls)}
        with pytest.raises(dataclasses.FrozenInstanceError):
            value.t = 1.0                                              # type: ignore[misc]


def test_cache_directory_follows_the_kernel_sources_content(tmp_path, monkeypatch):
    for name in jit.KERNEL_SOURCES:
        (tmp_path / name).write_bytes((jit._HERE / name).read_bytes())
    monkeypatch.setattr(jit, "_HERE", tmp_path)
    key = jit._source_hash()
    assert key == jit.CACHE_DIR.name if jit.CACHE_DIR is not None else True
    (tmp_path / "surface.py").touch()                                 # a new mtime alone: same key
    assert jit._source_hash() == key
    # editing only a callee's file (surface.py) must not find the caller's (contact_plant) cache
    src = (tmp_path / "surface.py").read_text()
    (tmp_path / "surface.py").write_text(src.replace("r < 1e-9", "r < 2e-9"))
    assert jit._source_hash() != key


def test_every_file_with_kernels_is_in_the_cache_key():
    with_kernels = {path.name for path in jit._HERE.glob("*.py")
                    if "@kernel" in path.read_text() or path.name == "jit.py"}
    assert with_kernels == set(jit.KERNEL_SOURCES)
