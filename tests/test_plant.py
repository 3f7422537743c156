"""Plant episode interface: validation, faults, integration failure, batch and engines."""

import math

import numpy as np
import pytest

from redundancy import IntegrationError, InvalidInputError, UnknownOptionError
from redundancy.plant import BatchHydraulicPlant, HydraulicPlant, PlantSample
from redundancy.plant import __all__ as plant_all

Q0 = np.array([1.5, -1.5, 0.2])


class _Samples:
    def __init__(self, pose, velocity, acceleration):
        self.pose, self.velocity, self.acceleration = pose, velocity, acceleration


class Heave:
    """Sinusoidal heave (and optionally pitch) of the platform, a local test motion."""

    def __init__(self, amplitude=0.1, frequency=0.25, pitch=0.0, nan_after=None):
        self.a, self.w, self.pitch, self.nan_after = (
            amplitude,
            2 * math.pi * frequency,
            pitch,
            nan_after,
        )

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        pose, vel, acc = (np.zeros((t.size, 6)) for _ in range(3))
        for col, amp in ((2, self.a), (4, self.pitch)):
            pose[:, col] = amp * np.sin(self.w * t) + (1.0 if col == 2 else 0.0)
            vel[:, col] = amp * self.w * np.cos(self.w * t)
            acc[:, col] = -amp * self.w**2 * np.sin(self.w * t)
        if self.nan_after is not None:
            acc[t >= self.nan_after, 2] = np.nan
        return _Samples(pose, vel, acc)


@pytest.fixture(scope="module")
def plant():
    return HydraulicPlant.thesis()


def test_all_is_sorted():
    assert list(plant_all) == sorted(plant_all)


def test_sample_fields_and_shapes(plant):
    plant.reset(Q0)
    s = plant.advance(0.0, 0.01, Q0, np.zeros(3))
    assert isinstance(s, PlantSample)
    assert s.t == pytest.approx(0.01)
    for name in (
        "q",
        "qdot",
        "q_measured",
        "cylinder_extension",
        "p_piston",
        "p_rod",
        "valve_command",
        "valve_flow",
        "valve_saturated",
    ):
        assert getattr(s, name).shape == (3,), name
    assert isinstance(s.pump_flow, float)
    assert s.valve_saturated.dtype == bool
    np.testing.assert_allclose(s.p_rod, 70e5)
    assert np.all(np.abs(s.valve_command) <= 1.0)
    np.testing.assert_allclose(s.cylinder_extension, plant.cylinders.extensions(s.q), atol=1e-12)


def test_options_are_checked():
    with pytest.raises(UnknownOptionError):
        HydraulicPlant.thesis(bulk_modulos=1e9)
    with pytest.raises(InvalidInputError):
        HydraulicPlant.thesis(rate=500.0)  # below the 1 kHz floor
    with pytest.raises(InvalidInputError):
        HydraulicPlant.thesis(bulk_modulus=-1.0)


def test_episode_inputs_are_checked(plant):
    fresh = HydraulicPlant.thesis()
    with pytest.raises(InvalidInputError):
        fresh.advance(0.0, 0.01, Q0, np.zeros(3))  # no reset
    plant.reset(Q0)
    with pytest.raises(InvalidInputError):
        plant.advance(0.0, 0.01, [np.nan, -1.5, 0.2], np.zeros(3))
    with pytest.raises(InvalidInputError):
        plant.advance(0.0, 0.0105, Q0, np.zeros(3))  # not a whole number of steps
    with pytest.raises(InvalidInputError):
        plant.advance(0.5, 0.01, Q0, np.zeros(3))  # not the plant's time
    with pytest.raises(InvalidInputError):
        plant.reset([1.5, -1.5, 0.5])  # cylinder 3 beyond its stroke
    with pytest.raises(InvalidInputError):
        plant.advance(0.0, 0.01, Q0, np.zeros(3), base=lambda t: 42)


def test_nan_and_out_of_range_valve_commands_are_flagged(plant):
    plant.reset(Q0)
    s = plant.apply_valves(0.0, 0.05, [np.nan, 3.0, -np.inf])
    assert "valve_command_nan:cylinder1" in s.faults
    assert "valve_command_clipped:cylinder2" in s.faults
    assert "valve_command_clipped:cylinder3" in s.faults
    np.testing.assert_allclose(s.valve_command, [0.0, 1.0, -1.0])
    assert np.all(np.isfinite(s.q))
    assert s.valve_saturated.tolist() == [False, True, True]


def test_integration_failure_raises_with_time_and_state(plant):
    plant.reset(Q0)
    t = 0.0
    with pytest.raises(IntegrationError) as info:
        for _ in range(10):
            t = plant.advance(t, 0.01, Q0, np.zeros(3), base=Heave(nan_after=0.0425)).t
    assert info.value.time == pytest.approx(0.043 + 0.001)
    assert info.value.state.shape == (25,)
    assert not np.all(np.isfinite(info.value.state))
    # The plant refuses to go on until it is reset.
    with pytest.raises(InvalidInputError):
        plant.advance(info.value.time, 0.01, Q0, np.zeros(3))


def test_out_of_range_state_raises():
    plant = HydraulicPlant.thesis()
    plant.reset(Q0, p_piston=[3e9, 52e5, 52e5])
    with pytest.raises(IntegrationError, match="out of range"):
        plant.advance(0.0, 0.01, Q0, np.zeros(3))


def test_runs_are_deterministic(plant):
    def run():
        plant.reset(Q0)
        t = 0.0
        for k in range(20):
            t = plant.advance(t, 0.01, Q0 + 0.01 * k, np.full(3, 1.0), base=Heave(pitch=0.02)).t
        return plant.state

    np.testing.assert_array_equal(run(), run())


def test_batch_equals_single_episodes():
    batch = BatchHydraulicPlant.thesis(3)
    single = HydraulicPlant.thesis()
    q0 = np.array([Q0, Q0 + [0.05, 0.0, 0.02], Q0 - [0.05, 0.1, 0.05]])
    bases = [None, Heave(), Heave(amplitude=0.05, pitch=0.03)]
    batch_bases = [Heave(amplitude=0.0), Heave(), Heave(amplitude=0.05, pitch=0.03)]
    batch.reset(q0)
    t = 0.0
    for k in range(15):
        q_ref = q0 + 0.003 * k
        s = batch.advance(t, 0.01, q_ref, np.full((3, 3), 0.3), base=batch_bases)
        t = s.t
    assert s.q.shape == (3, 3) and len(s.faults) == 3 and s.pump_flow.shape == (3,)
    for b in range(3):
        single.reset(q0[b])
        t = 0.0
        for k in range(15):
            q_ref = q0[b] + 0.003 * k
            base = bases[b]
            r = single.advance(t, 0.01, q_ref, np.full(3, 0.3), base=base)
            t = r.t
        np.testing.assert_allclose(r.q, s.q[b], rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.p_piston, s.p_piston[b], rtol=1e-12)


def test_batch_shared_base_and_open_loop():
    batch = BatchHydraulicPlant.thesis(2)
    batch.reset(Q0)
    s = batch.apply_valves(0.0, 0.02, [[0.0, 0.0, 0.5], [0.0, 0.0, np.nan]], base=Heave())
    assert s.faults[1] == ("valve_command_nan:cylinder3",)
    assert s.qdot[0, 2] > 0.01 and abs(s.qdot[1, 2]) < 1e-3


def test_virtual_machine_engine_matches_compiled(plant):
    if plant.engine != "compiled":
        pytest.skip("no C compiler: only the VM engine is available")
    vm = HydraulicPlant.thesis(engine="casadi-vm")
    results = []
    for p in (plant, vm):
        p.reset(Q0)
        t = 0.0
        for _ in range(5):
            t = p.advance(t, 0.01, Q0 + 0.02, np.full(3, 0.5), base=Heave(pitch=0.05)).t
        results.append(p.state)
    np.testing.assert_allclose(results[0], results[1], rtol=1e-10, atol=1e-12)


def test_pump_overload_is_flagged(plant):
    plant.reset(Q0)
    # Retracting takes A2 |xdot| from the supply: ~11 L/min per cylinder at full opening.
    s = plant.apply_valves(0.0, 0.1, [-1.0, -1.0, -1.0])
    assert "pump_overload" in s.faults
    assert s.peak_pump_flow > plant.cylinders.supply.pump_flow


def test_runs_on_the_motion_module_platform():
    motion = pytest.importorskip("redundancy.motion")
    try:
        source = motion.platform_motion("moderate", seed=1)
    except Exception as exc:  # the motion module is developed alongside
        pytest.skip(f"redundancy.motion not usable yet: {exc}")
    plant = HydraulicPlant.thesis(mount=(0.0, 0.0, 0.2))
    plant.reset(Q0)
    t = 0.0
    for _ in range(100):
        s = plant.advance(t, 0.01, Q0, np.zeros(3), base=source.sample)
        t = s.t
    assert np.all(np.isfinite(s.q))
    assert np.max(np.abs(s.q - Q0)) < 0.02  # the servos hold the joints on the moving base


def test_stiffest_hydraulics_stay_stable_at_one_kilohertz():
    # Stiffest oil column the documented ranges allow (beta 1.4 GPa, small dead volume), full
    # openings and reversals, and the mechanical stop: backward-Euler hydraulics must not ring up.
    plant = HydraulicPlant.thesis(bulk_modulus=1.4e9, dead_volume=2e-5, switch_margin=0.0)
    plant.reset([1.5, -1.5, 0.11])
    t = 0.0
    for k in range(100):
        u = [1.0, -1.0, 1.0] if (k // 25) % 2 == 0 else [-1.0, 1.0, -1.0]
        s = plant.apply_valves(t, 0.01, u)
        t = s.t
        assert np.all(s.p_piston >= 0.0) and np.all(s.p_piston < 250e5)
    s = plant.apply_valves(t, 0.2, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(s.qdot, 0.0, atol=1e-3)
