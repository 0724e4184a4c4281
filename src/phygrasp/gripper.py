"""The one two-finger parallel gripper model, shared by the analytical labeller and the simulator.

A force-controlled parallel-jaw gripper: the fingers close until each presses with ``grip_force``
newtons (the squeeze), as a real force-controlled gripper does. Each finger pad is a disc of
radius ``contact_radius``; a soft-finger contact on such a pad can resist a moment about the
contact normal of up to ``torsion_coefficient(mu) * f_n`` (uniform pressure on a disc gives
(2/3) * mu * radius). ``max_force`` is the largest squeeze the hand can apply: a pair's admissible
squeeze interval [s_min, s_max] (docs/force-model.md §5.1) ends at min(s_max, max_force) for it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Gripper:
    max_width: float = 0.14  # m, widest opening
    min_width: float = 0.0  # m, narrowest closing (e.g. pad thickness); pairs narrower are refused
    grip_force: float = 20.0  # N, squeeze each finger applies when closed
    contact_radius: float = 0.01  # m, finger pad radius (soft-finger torsional friction)
    max_force: float = 70.0  # N, the largest squeeze it can apply (a Franka hand: 70 N continuous)

    def __post_init__(self) -> None:
        if not 0 <= self.min_width < self.max_width:
            raise ValueError(f"need 0 <= min_width < max_width, got {self.min_width}, {self.max_width}")
        if self.grip_force <= 0 or self.contact_radius <= 0:
            raise ValueError("grip_force and contact_radius must be positive")
        if not self.grip_force <= self.max_force:
            raise ValueError(
                f"grip_force {self.grip_force} N exceeds max_force {self.max_force} N, the largest squeeze the gripper can apply"
            )

    def torsion_coefficient(self, mu):
        """gamma with |tau_n| <= gamma * f_n, for friction ``mu`` (scalar or array)."""
        return (2.0 / 3.0) * mu * self.contact_radius

    def fits(self, width):
        """Whether the gripper can close on a pair this wide (scalar or array)."""
        return (width >= self.min_width) & (width <= self.max_width)

    @classmethod
    def from_config(cls, cfg: dict) -> Gripper:
        keys = ("max_width", "min_width", "grip_force", "contact_radius", "max_force")
        return cls(**{k: float(cfg[k]) for k in keys if k in cfg})

    def to_dict(self) -> dict:
        return asdict(self)
