"""Grasp trials in PyBullet: the object as one multibody of its parts, the shared gripper, lift test.

decomposition.convex_parts(...)   per-part convex hulls (coacd), cached per object
scene.part_inertials / build_object   the object multibody, mass properties = the instance's
gripper_sim.build_gripper(...)    force-limited, gear-coupled two-pad gripper on a lift joint
trial.simulate_pairs(...)         the entry point: one result dict per contact pair
"""

from phygrasp.lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {"simulate_pairs": "trial"})
