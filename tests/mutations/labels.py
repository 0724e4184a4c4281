"""Mutations of labels: the analytical labeller's reason decisions (grasps/forces.py,
grasps/candidates.py; see tests/mutations/__init__.py). Each is caught by a boundary test that
pins the decision from both sides with a closed form."""

from . import Mutation

FORCES = "tests/test_grasps_forces.py"
GEOMETRY = "tests/test_grasps_geometry.py"
GRIP = f"{FORCES}::test_grip_force_decides_at_the_least_squeeze_from_both_sides"
FRAGILITY = f"{FORCES}::test_fragility_decides_at_each_contacts_normal_force_from_both_sides"
LIMIT = "tests/test_grasps_squeeze_limit.py"

MUTATIONS: list[Mutation] = [
    Mutation(  # the screen then proves grip_force_exceeded for a grip 2 % above s*
        "labels.squeeze_lower_bound_5pct_high",
        "grasps/forces.py",
        "    return L.T\n",
        "    return 1.05 * L.T\n",
        (f"{GRIP}[True-equal]",),
    ),
    Mutation(  # both SOCPs' friction cones 5 % wider: a grip 2 % below s* holds
        "labels.socp_friction_cone_5pct_wider",
        "grasps/forces.py",
        "A[:, row, fn] = -mu[:, i]",
        "A[:, row, fn] = -1.05 * mu[:, i]",
        (f"{GRIP}[False-equal]",),
    ),
    Mutation(
        "labels.fragility_solve_5pct_slack",
        "grasps/forces.py",
        "if st == 0 and t <= 1 + REL_TOL:",
        "if st == 0 and t <= 1.05:",
        (f"{FRAGILITY}[False-0]",),
    ),
    Mutation(
        "labels.fragility_certificate_5pct_slack",
        "grasps/forces.py",
        "t_bound[j].max() <= 1 + REL_TOL",
        "t_bound[j].max() <= 1.05",
        (f"{FRAGILITY}[True-0]",),
    ),
    Mutation(  # the fragility SOCP limits contact 2 by contact 1's part
        "labels.fragility_uses_contact1_limit_for_both",
        "grasps/forces.py",
        "A[:, row, 0], A[:, row, fn] = -1.0, inv_fmax[:, i]",
        "A[:, row, 0], A[:, row, fn] = -1.0, inv_fmax[:, 0]",
        (f"{FRAGILITY}[False-1]",),
    ),
    Mutation(  # s_max ignores contact 2's limit
        "labels.squeeze_limit_ignores_contact2_limit",
        "grasps/forces.py",
        "A[:, row, fn] = inv_fmax[:, i]  # 1 - fn / fmax >= 0",
        "A[:, row, fn] = inv_fmax[:, i] * (i == 0)  # 1 - fn / fmax >= 0",
        (f"{LIMIT}::test_closed_form_with_the_normals_on_the_axis[False]",),
    ),
    Mutation(  # the limit problem loses its cap row (ill-scaled where a part has no practical limit)
        "labels.squeeze_limit_without_its_cap_row",
        "grasps/squeeze_limit.py",
        "b[:, cap_row] = checker.gripper.max_force",
        "b[:, cap_row] = 1e9",
        (f"{LIMIT}::test_the_cap_keeps_every_solve_at_the_hands_scale",),
    ),
    Mutation(  # a candidate whose squeeze interval is empty counts as admissible
        "labels.force_aware_admits_an_empty_interval",
        "grasps/force_aware.py",
        "held |= end >= s_min * (1 - 2 * REL_TOL)",
        "held |= end >= 0",
        ("tests/test_grasps_force_aware.py::test_admissible_is_where_some_fixed_force_check_passes",),
    ),
    Mutation(  # the explicit-line screen admits squeezes beyond the hand's max_force
        "labels.force_aware_screen_ignores_the_max_force",
        "grasps/force_aware.py",
        'held = d["U"][J].max(1) <= np.minimum(d["lim_lo"][J].min(1), cap) * (1 - 2 * REL_TOL)',
        'held = d["U"][J].max(1) <= d["lim_lo"][J].min(1) * (1 - 2 * REL_TOL)',
        ("tests/test_grasps_force_aware.py::test_admissible_is_where_some_fixed_force_check_passes",),
    ),
    Mutation(  # the least-squeeze screen gives up at the grip force instead of the hand's max_force
        "labels.force_aware_screens_at_the_grip_force",
        "grasps/force_aware.py",
        'if checker.screen and d["L"][j].max() > cap * (1 + 2 * REL_TOL):',
        'if checker.screen and d["L"][j].max() > checker.gripper.grip_force:',
        ("tests/test_grasps_force_aware.py::test_admissible_is_where_some_fixed_force_check_passes",),
    ),
    Mutation(  # the s_max screen skips wrenches that may hold the minimum
        "labels.squeeze_limit_screen_5pct_slack",
        "grasps/squeeze_limit.py",
        "open_ &= ~(low > s_max[:, None] * (1 + 2 * REL_TOL))",
        "open_ &= ~(low > s_max[:, None] * 0.95)",
        (f"{LIMIT}::test_matches_an_independent_joint_cvxpy_formulation_with_and_without_screens",),
    ),
    Mutation(  # an s_max 0.1 % below the grip force it was certified at is trusted
        "labels.squeeze_limit_trusts_an_s_max_below_the_grip_force",
        "grasps/squeeze_limit.py",
        "np.maximum(F, s_min) * (1 - 2 * REL_TOL)",
        "np.maximum(F, s_min) * (1 - 1e-3)",
        (f"{LIMIT}::test_s_max_is_trusted_down_to_2e_6_below_the_certified_grip_force",),
    ),
    Mutation(  # Nguyen's test at p2 with p1's part friction
        "labels.antipodal_uses_contact1_friction_for_both",
        "grasps/candidates.py",
        "mu2 = np.where(part2 >= 0, friction[np.maximum(part2, 0)], 0.0)",
        "mu2 = mu1",
        (f"{GEOMETRY}::test_not_antipodal_at_each_contacts_own_part_friction[2]",),
    ),
    Mutation(
        "labels.friction_cone_1_uses_1.1_mu",
        "grasps/candidates.py",
        "cos1 = 1.0 / np.sqrt(1.0 + np.asarray(mu1) ** 2)",
        "cos1 = 1.0 / np.sqrt(1.0 + (1.1 * np.asarray(mu1)) ** 2)",
        (f"{GEOMETRY}::test_antipodal_at_each_contacts_cone_half_angle",),
    ),
    Mutation(
        "labels.max_width_5pct_slack",
        "grasps/candidates.py",
        "width > gripper.max_width",
        "width > 1.05 * gripper.max_width",
        (f"{GEOMETRY}::test_width_limits_from_both_sides",),
    ),
    Mutation(
        "labels.pad_tolerance_doubled",
        "grasps/candidates.py",
        ">= radius - tolerance",
        ">= radius - 2 * tolerance",
        (f"{GEOMETRY}::test_pad_collision_at_the_clearance_from_both_sides",),
    ),
    Mutation(  # a steeper exit taken for a tangential one: rays that leave cleanly become grazing
        "labels.grazing_limit_widened",
        "grasps/candidates.py",
        "GRAZING_COS = 0.02",
        "GRAZING_COS = 0.03",
        ("tests/test_grasps_acceptance.py::test_the_grazing_limit_is_a_cosine_of_0_02_from_both_sides",),
    ),
    Mutation(  # a tangential hit taken for an exit
        "labels.grazing_limit_narrowed",
        "grasps/candidates.py",
        "GRAZING_COS = 0.02",
        "GRAZING_COS = 0.01",
        ("tests/test_grasps_acceptance.py::test_the_grazing_limit_is_a_cosine_of_0_02_from_both_sides",),
    ),
]
