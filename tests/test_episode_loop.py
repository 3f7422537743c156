"""The episode loop's end-stop forces: computed once for the whole episode, as per sample."""

from types import SimpleNamespace

import numpy as np

from redundancy.episode.loop import end_stop_forces, end_stop_forces_batch
from redundancy.plant import HydraulicPlant


def test_end_stop_forces_batch_equals_the_per_sample_forces_bit_for_bit():
    plant = HydraulicPlant.thesis()
    rng = np.random.default_rng(0)
    lo, hi = plant.cylinders.joint_lower, plant.cylinders.joint_upper
    n = 500
    q = lo + (hi - lo) * rng.uniform(-0.1, 1.1, (n, 3))
    qdot = rng.normal(0.0, 0.5, (n, 3))
    x = rng.uniform(-0.01, 0.31, (n, 3))
    batch = end_stop_forces_batch(plant, x, q, qdot)
    single = np.array(
        [
            end_stop_forces(plant, SimpleNamespace(cylinder_extension=x[i], q=q[i], qdot=qdot[i]))
            for i in range(n)
        ]
    )
    assert np.count_nonzero(batch) > 50  # samples on a stop are in the set
    assert np.array_equal(batch, single)


def test_end_stop_force_is_spring_plus_damper_into_the_stop():
    plant = HydraulicPlant.thesis()
    params = plant.parameters
    q = 0.5 * (plant.cylinders.joint_lower + plant.cylinders.joint_upper)
    qdot = np.array([0.1, -0.2, 0.05])
    rate = np.array([c.length_rate(q[i]) for i, c in enumerate(plant.cylinders.cylinders)])
    xdot = rate * qdot
    stroke = plant.cylinders.stroke
    x = np.array([-1e-3, stroke[1] + 2e-3, 0.5 * stroke[2]])  # below, above, inside
    force = end_stop_forces_batch(plant, x[None], q[None], qdot[None])[0]
    expected_0 = max(params.stop_stiffness * 1e-3 + params.stop_damping * -xdot[0], 0.0)
    expected_1 = max(params.stop_stiffness * 2e-3 + params.stop_damping * xdot[1], 0.0)
    np.testing.assert_allclose(force, [expected_0, expected_1, 0.0], rtol=1e-12, atol=0.0)
