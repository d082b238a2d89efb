"""The thesis's limb noise model (§4.3): a sampled, seeded, reproducible perturbation."""

from __future__ import annotations

import numpy as np

from drake_servo.analysis.simulation import simulate, simulate_batch
from drake_servo.diagrams.scenario import LawConfig, NoiseConfig, RunConfig, Scenario, resolve
from drake_servo.features.limbs import limb_noise_rotations


def test_noise_rotations_have_the_requested_amplitude_and_depend_only_on_seed_and_frame():
    R = limb_noise_rotations(7, 12, 500, np.deg2rad(0.2))
    np.testing.assert_allclose(
        R @ R.transpose(0, 2, 1), np.broadcast_to(np.eye(3), R.shape), atol=1e-12
    )
    angles = np.arccos(np.clip((np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))
    assert angles.max() <= np.deg2rad(0.2) + 1e-9
    assert angles.max() > 0.9 * np.deg2rad(0.2)  # the amplitude is reached
    limb_noise_rotations.cache_clear()
    np.testing.assert_array_equal(R, limb_noise_rotations(7, 12, 500, np.deg2rad(0.2)))
    assert not np.allclose(R, limb_noise_rotations(7, 13, 500, np.deg2rad(0.2)))


def test_noisy_runs_are_reproducible_from_their_seed_and_stay_near_the_goal():
    noisy = Scenario(noise=NoiseConfig(limb_noise_deg=0.2, seed=5), run=RunConfig(duration=8.0))
    first, again = simulate(noisy).summary, simulate(noisy).summary
    other = simulate(
        Scenario(noise=NoiseConfig(limb_noise_deg=0.2, seed=6), run=RunConfig(duration=8.0))
    ).summary
    keys = ("final_translation_error_m", "final_rotation_error_rad")
    assert [first[k] for k in keys] == [again[k] for k in keys]
    assert [first[k] for k in keys] != [other[k] for k in keys]
    # 0.2° of limb noise keeps the Gough-Stewart within a few millimetres and milliradians.
    for s in (first, other):
        assert s["failure"] is None
        assert s["final_translation_error_m"] < 5e-3 and s["final_rotation_error_rad"] < 2e-2
        assert s["final_translation_error_m"] > 1e-6  # the noise does show


def test_the_space_robot_reaches_its_goal_under_the_thesis_noise():
    """§4.3.3 (Fig. 4.34, 4.36): the Space robot's limb servo is robust to 0.2° of limb noise.
    Every seed runs the 15 s from the robot file's start without stopping (its proposed camera
    keeps every leg end 40 px inside the image) and ends within 2 cm of the goal, from 87 mm
    (a robot of unit-circle base and platform, in metres: the noise leaves it a jitter of about
    a centimetre, docs/noise.md)."""
    scenario = Scenario(
        robot="space", law=LawConfig(name="limbs"), noise=NoiseConfig(limb_noise_deg=0.2)
    )
    setup = resolve(scenario)
    # The 20 seeds' loops in one batch (as each alone, within the integrator's accuracy).
    results = simulate_batch([setup.updated({"noise.seed": seed}) for seed in range(20)])
    finals = []
    for seed, result in enumerate(results):
        summary = result.summary
        assert summary["noise_seed"] == seed
        assert summary["failure"] is None, (seed, summary["failure"])
        finals.append(summary["final_translation_error_m"])
    initial = summary["initial_translation_error_m"]
    assert max(finals) < 0.02 and np.median(finals) < 0.01 < initial, (finals, initial)
