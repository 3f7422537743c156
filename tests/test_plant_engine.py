"""The plant's generated step: parameters as inputs, one library per structure, bounded cache."""

import math
import os
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from redundancy import _compile
from redundancy.plant import HydraulicPlant

Q0 = np.array([1.5, -1.5, 0.2])
AMPLITUDE = np.array([0.1, 0.15, 0.05])


class _Samples:
    def __init__(self, pose, velocity, acceleration):
        self.pose, self.velocity, self.acceleration = pose, velocity, acceleration


def sine_base(t):
    """Heave 0.1 m and pitch 0.03 rad at 0.2 Hz."""
    w = 2 * math.pi * 0.2
    pose, vel, acc = (np.zeros((t.size, 6)) for _ in range(3))
    for col, amp in ((2, 0.1), (4, 0.03)):
        pose[:, col] = amp * np.sin(w * t)
        vel[:, col] = amp * w * np.cos(w * t)
        acc[:, col] = -amp * w * w * np.sin(w * t)
    pose[:, 2] += 1.0
    return _Samples(pose, vel, acc)


def episode(**options):
    """One second of sinusoidal joint references on the moving base, 100 control calls."""
    plant = HydraulicPlant.thesis(**options)
    plant.reset(Q0)
    t, peak = 0.0, 0.0
    w = 0.4 * math.pi
    for k in range(1, 101):
        q_ref = Q0 + AMPLITUDE * math.sin(w * 0.01 * k)
        qdot_ref = AMPLITUDE * w * math.cos(w * 0.01 * k)
        sample = plant.advance(t, 0.01, q_ref, qdot_ref, sine_base)
        t, peak = sample.t, max(peak, sample.peak_pump_flow)
    return plant, plant.state[0], peak


# Final states of ``episode`` computed with the step as it was before its parameters became
# inputs (numbers compiled into the library); the step is the same function, so only round-off
# may differ.
GOLDEN = {
    "default": ([
        1.595128994308522, -1.3572747033397092, 0.2475619709985943,
        0.03921572666573579, 0.05727517761876924, 0.018806930532910805,
        5619709.5942839775, 6152167.774959885, 5401319.517829054,
        0.10105288418613474, 0.06562586827608385, 0.17626949663912037,
        0.8082456110446898, -1.3437594035466152, 2.274991632070119,
        -0.00802799219743342, -0.0063955709590056324, -0.0058093390088594194,
        3.4063615606667926e-05, 1.614079416624754e-05, 5.9794945587425896e-05,
        2.7544785284629918e-05, 5631311.252285234, 6154957.34940384,
        5407372.452381796,
    ], 6.191567565655057e-05),
    "pi, soft oil": ([
        1.5987333859734376, -1.350494106444116, 0.2491464896568858,
        0.04193692843527534, 0.06309773416047465, 0.021852376744344374,
        5611130.335744558, 6149183.141780994, 5405436.071527177,
        0.1101585150010719, 0.07071286400731006, 0.20423088262714212,
        0.9111341847974082, 0.3902895438796019, 1.4164154970568674,
        2.1535573922856526, 1.3328128404464203, 3.5134120197243295,
        3.53274091278404e-05, 1.688627718730343e-05, 6.179599744498335e-05,
        2.8560121009238695e-05, 5627974.689716958, 6155565.094369363,
        5410743.982492334,
    ], 4.189149421437974e-05),
}
OPTIONS = {"default": {}, "pi, soft oil": {"servo_mode": "pi", "bulk_modulus": 0.9e9}}


@pytest.mark.parametrize("case", list(GOLDEN))
def test_plant_episode_is_unchanged_to_round_off(case):
    plant, state, peak = episode(**OPTIONS[case])
    expected, expected_peak = GOLDEN[case]
    np.testing.assert_allclose(state, expected, rtol=1e-11, atol=1e-15)
    assert peak == pytest.approx(expected_peak, rel=1e-11)


def test_parameters_are_inputs_of_one_step_function():
    soft = HydraulicPlant.thesis(bulk_modulus=0.9e9, viscous_friction=1000.0)
    stiff = HydraulicPlant.thesis(bulk_modulus=1.4e9)
    assert soft.model.parameter_names == stiff.model.parameter_names
    assert soft.model.step_function(True) is stiff.model.step_function(True)
    names = soft.model.parameter_names
    values = dict(zip(names, soft.model.parameters, strict=True))
    assert values["bulk_modulus"] == 0.9e9 and values["viscous_friction"] == 1000.0
    assert dict(zip(names, stiff.model.parameters, strict=True))["bulk_modulus"] == 1.4e9
    # different parameters, different motion
    _, a, _ = episode(bulk_modulus=0.9e9)
    _, b, _ = episode(bulk_modulus=1.4e9)
    assert np.abs(a[6:9] - b[6:9]).max() > 1.0  # pressures [Pa]


def test_compiled_and_vm_engines_agree_on_a_non_default_parameter_set():
    compiled = HydraulicPlant.thesis(servo_mode="pi-ff", bulk_modulus=1.0e9)
    if compiled.engine != "compiled":
        pytest.skip("no C compiler: only the VM engine is available")
    vm = HydraulicPlant.thesis(servo_mode="pi-ff", bulk_modulus=1.0e9, engine="casadi-vm")
    for plant in (compiled, vm):
        plant.reset(Q0)
    for k in range(5):
        q_ref = Q0 + 0.01 * (k + 1)
        a = compiled.advance(0.01 * k, 0.01, q_ref, np.full(3, 1.0), sine_base)
        b = vm.advance(0.01 * k, 0.01, q_ref, np.full(3, 1.0), sine_base)
    np.testing.assert_allclose(a.q, b.q, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(a.p_piston, b.p_piston, rtol=1e-12)


@pytest.mark.slow
def test_one_library_serves_every_parameter_set(tmp_path):
    """A fresh process with its own cache builds two libraries (fixed and moving base) for
    three parameter sets of the same structure."""
    if _compile.find_compiler() is None:
        pytest.skip("no C compiler")
    code = textwrap.dedent(
        """
        import numpy as np
        from redundancy.motion import platform_motion
        from redundancy.plant import HydraulicPlant
        motion = platform_motion("moderate", seed=0)
        q0 = np.array([1.5, -1.5, 0.2])
        for bulk in (0.9e9, 1.2e9, 1.4e9):
            plant = HydraulicPlant.thesis(bulk_modulus=bulk, dead_volume=2e-4)
            plant.reset(q0)
            plant.advance(0.0, 0.01, q0, np.zeros(3))  # fixed base
            plant.advance(0.01, 0.01, q0, np.zeros(3), motion.sample)  # moving base
        """
    )
    env = {**os.environ, _compile.CACHE_ENV: str(tmp_path)}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, capture_output=True)
    assert len(list((tmp_path / "plant").glob("*.so"))) == 2
    assert not [p for p in (tmp_path / "plant").iterdir() if p.suffix != ".so"]  # no leftovers


def _source(i):
    return f"int value_{i}(void) {{ return {i}; }}\n"


def test_cache_keeps_at_most_its_limit_and_evicts_the_least_recently_used(tmp_path, monkeypatch):
    if _compile.find_compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv(_compile.CACHE_ENV, str(tmp_path))
    folder = tmp_path / "toy"
    first = _compile.load_library(_source(0), "toy", limit=2)
    assert first.value_0() == 0
    _compile.load_library(_source(1), "toy", limit=2)
    oldest = {p.name for p in folder.glob("*.so")}
    # using the first library again makes the second the least recently used
    for p in folder.glob("*.so"):
        os.utime(p, (time.time() - 100, time.time() - 100))
    _compile.load_library(_source(0), "toy", limit=2)
    _compile.load_library(_source(2), "toy", limit=2)
    kept = {p.name for p in folder.glob("*.so")}
    assert len(kept) == 2
    (evicted,) = oldest - kept
    assert _compile.load_library(_source(1), "toy", limit=2).value_1() == 1  # rebuilt
    assert len(list(folder.glob("*.so"))) == 2
    assert evicted == next(p.name for p in folder.glob("*.so") if p.name not in kept)


def test_a_failing_build_is_a_typed_error_and_leaves_nothing(tmp_path, monkeypatch):
    if _compile.find_compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv(_compile.CACHE_ENV, str(tmp_path))
    with pytest.raises(_compile.CompileError, match="failed"):
        _compile.load_library("this is not C", "toy")
    assert list((tmp_path / "toy").iterdir()) == []


def test_cache_location_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv(_compile.CACHE_ENV, str(tmp_path / "a"))
    assert _compile.cache_dir("plant") == tmp_path / "a" / "plant"
    monkeypatch.delenv(_compile.CACHE_ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "b"))
    assert _compile.cache_dir("plant") == tmp_path / "b" / "redundancy" / "plant"


def test_a_table_on_the_plant_grid_gives_the_same_run_as_sampling_it():
    from redundancy.motion import TabulatedMotion, platform_motion

    table = TabulatedMotion(platform_motion("moderate", seed=1), 0.0, 1e-3, 1001)
    states = []
    for base in (table, table.sample):  # sliced directly / called at every interval
        plant = HydraulicPlant.thesis()
        plant.reset(Q0)
        t = 0.0
        for k in range(50):
            t = plant.advance(t, 0.01, Q0 + 0.002 * k, np.full(3, 0.2), base).t
        states.append(plant.state)
        assert (plant._table is not None) == (base is table)  # the direct path was taken
    np.testing.assert_array_equal(states[0], states[1])
