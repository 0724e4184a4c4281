"""Mutations of pair_check (see tests/mutations/__init__.py)."""

from . import Mutation

PATH = "grasps/pair_check.py"
T = "tests/test_pair_check.py::"

MUTATIONS: list[Mutation] = [
    Mutation(
        "pair_check.antipodal_ignores_contact_i",
        PATH,
        "ok = (-np.sum(axis * self.normals[i], -1) >= self.cos) & (",
        "ok = (",
        (T + "test_antipodal_cone_boundary_at_contact_i_alone",),
    ),
    Mutation(
        "pair_check.antipodal_ignores_contact_j",
        PATH,
        " & (np.sum(axis * self.normals[j], -1) >= self.cos)",
        "",
        (T + "test_antipodal_cone_boundary_at_contact_j_alone",),
    ),
    Mutation(  # the cone's half-angle taken as its full angle: 30 deg instead of 15
        "pair_check.antipodal_cone_doubled",
        PATH,
        "np.cos(np.deg2rad(antipodal_deg))",
        "np.cos(np.deg2rad(2 * antipodal_deg))",
        (T + "test_antipodal_cone_boundary_at_contact_i_alone", T + "test_antipodal_cone_boundary_at_contact_j_alone"),
    ),
    Mutation(  # a sign-agnostic normal at i: an inward-facing normal passes
        "pair_check.antipodal_ignores_normal_sign_at_i",
        PATH,
        "-np.sum(axis * self.normals[i], -1) >= self.cos",
        "np.abs(np.sum(axis * self.normals[i], -1)) >= self.cos",
        (T + "test_a_normal_facing_the_other_finger_is_not_antipodal",),
    ),
    Mutation(  # an obstacle may come twice the tolerance into the pad
        "pair_check.pad_tolerance_doubled",
        PATH,
        "clearance >= r - pad_tolerance",
        "clearance >= r - 2 * pad_tolerance",
        (T + "test_pad_clearance_boundary_at_contact_i_alone", T + "test_pad_clearance_boundary_at_contact_j_alone"),
    ),
    Mutation(  # stricter than documented: only half the tolerance is granted
        "pair_check.pad_tolerance_halved",
        PATH,
        "clearance >= r - pad_tolerance",
        "clearance >= r - 0.5 * pad_tolerance",
        (T + "test_pad_clearance_boundary_at_contact_i_alone", T + "test_pad_clearance_boundary_at_contact_j_alone"),
    ),
    Mutation(
        "pair_check.valid_mask_ignores_pad_j",
        PATH,
        "anti & self.pad_clear[i] & self.pad_clear[j]",
        "anti & self.pad_clear[i]",
        (T + "test_pad_clearance_boundary_at_contact_j_alone",),
    ),
    Mutation(
        "pair_check.reasons_ignores_pad_j",
        PATH,
        "pads = self.pad_clear[i] & self.pad_clear[j]",
        "pads = self.pad_clear[i]",
        (T + "test_pad_clearance_boundary_at_contact_j_alone",),
    ),
    Mutation(  # reasons lets pairs up to 10 % wider than the gripper through
        "pair_check.reasons_max_width_slack",
        PATH,
        '("too_wide", width > self.gripper.max_width)',
        '("too_wide", width > 1.1 * self.gripper.max_width)',
        (T + "test_max_width_is_inclusive_and_a_hair_beyond_is_too_wide",),
    ),
    Mutation(
        "pair_check.reasons_drops_min_width",
        PATH,
        '("too_narrow", width < self.gripper.min_width),',
        "",
        (T + "test_min_width_is_inclusive_and_a_hair_short_is_too_narrow",),
    ),
    Mutation(  # the whole order reversed: pad fit first, width last
        "pair_check.reasons_order_reversed",
        PATH,
        '("pad_collision", ~pads),\n            ("not_antipodal", ~anti),\n'
        '            ("too_narrow", width < self.gripper.min_width),\n'
        '            ("too_wide", width > self.gripper.max_width),',
        '("too_wide", width > self.gripper.max_width),\n'
        '            ("too_narrow", width < self.gripper.min_width),\n'
        '            ("not_antipodal", ~anti),\n            ("pad_collision", ~pads),',
        (T + "test_first_failure_is_reported_width_then_antipodality_then_pad",),
    ),
    Mutation(  # a copy-paste slip: both contacts snapped from p1
        "pair_check.check_contacts_snaps_p2_from_p1",
        PATH,
        "self.reasons(self.nearest(p1), self.nearest(p2))",
        "self.reasons(self.nearest(p1), self.nearest(p1))",
        (T + "test_check_contacts_snaps_off_cloud_points_to_the_nearest_cloud_point",),
    ),
    Mutation(  # the pad's own contact point counted as an obstacle (refuses all under a negative tolerance)
        "pair_check.pad_clearance_counts_the_touched_point",
        PATH,
        "clearance = np.where(index[:, 0] == np.arange(len(self.xyz)), distance[:, 1], distance[:, 0])",
        "clearance = distance[:, 0]",
        (T + "test_a_negative_tolerance_demands_clearance_beyond_the_pad_but_ignores_the_touched_point",),
    ),
]
