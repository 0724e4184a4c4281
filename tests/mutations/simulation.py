"""Mutations of simulation (see tests/mutations/__init__.py)."""

from . import Mutation

TRIAL = "simulation/trial.py"
SIM = "tests/test_simulation.py::"

MUTATIONS: list[Mutation] = [
    Mutation(
        "simulation.break_limit_doubled",
        TRIAL,
        "if force > limit[part]:",
        "if force > 2 * limit[part]:",
        (SIM + "test_a_part_breaks_when_one_pad_pushes_it_beyond_its_limit",),
    ),
    Mutation(
        "simulation.break_reads_part_0_limit",
        TRIAL,
        "if force > limit[part]:",
        "if force > limit[0]:",
        (SIM + "test_a_part_breaks_when_one_pad_pushes_it_beyond_its_limit",),
    ),
    Mutation(
        "simulation.slip_threshold_doubled",
        TRIAL,
        '> opts["max_slip"]',
        '> 2 * opts["max_slip"]',
        (SIM + "test_slip_and_rotation_thresholds_are_the_configured_ones",),
    ),
    Mutation(
        "simulation.rotation_never_checked",
        TRIAL,
        "if moved or turned:",
        "if moved:",
        (SIM + "test_slip_and_rotation_thresholds_are_the_configured_ones",),
    ),
    Mutation(
        "simulation.approach_tolerance_sign_flipped",
        TRIAL,
        '< -opts["approach_tolerance"]',
        '< opts["approach_tolerance"]',
        (SIM + "test_approach_collision_is_a_pad_overlap_beyond_the_tolerance",),
    ),
    Mutation(
        "simulation.approach_tolerance_tripled",
        TRIAL,
        '< -opts["approach_tolerance"]',
        '< -3 * opts["approach_tolerance"]',
        (SIM + "test_approach_collision_is_a_pad_overlap_beyond_the_tolerance",),
    ),
    Mutation(
        "simulation.approach_ignores_hull_margin",
        TRIAL,
        "c[8] + info[11] <",
        "c[8] <",
        (SIM + "test_approach_collision_is_a_pad_overlap_beyond_the_tolerance",),
    ),
    Mutation(
        "simulation.width_refusal_with_10pc_slack",
        TRIAL,
        "if width > gripper.max_width or width < gripper.min_width:",
        "if width > 1.1 * gripper.max_width or width < 0.9 * gripper.min_width:",
        (SIM + "test_width_refusal_is_exactly_the_gripper_range",),
    ),
    Mutation(
        "simulation.squeeze_exceeds_grip_force",
        "simulation/gripper_sim.py",
        "targetVelocity=speed, force=gripper.grip_force,",
        "targetVelocity=speed, force=1.5 * gripper.grip_force,",
        (SIM + "test_friction_needed_to_hold_a_box_is_m_g_over_2f",),
    ),
]
