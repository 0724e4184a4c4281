type: object
additionalProperties: false
description: the two-finger force-controlled parallel gripper shared by labelling and simulation
properties:
  max_width: {type: number, exclusiveMinimum: 0, default: 0.14, description: m, widest opening}
  min_width: {type: number, minimum: 0, default: 0.0, description: m, narrowest closing}
  grip_force: {type: number, exclusiveMinimum: 0, default: 20.0, description: N, squeeze each finger applies}
  contact_radius: {type: number, exclusiveMinimum: 0, default: 0.01, description: m, finger pad radius}
  max_force: {type: number, exclusiveMinimum: 0, default: 70.0, description: "N, the largest squeeze the gripper can apply (a Franka hand: 70 N continuous); the upper end of a pair's admissible interval is min(s_max, max_force); grip_force must not exceed it"}
