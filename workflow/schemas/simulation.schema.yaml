type: object
additionalProperties: false
description: PyBullet grasp trials (phygrasp.simulation); the coacd_* keys and convex_tolerance shape the convex decomposition, the rest the trial (their library defaults are these)
properties:
  time_step: {type: number, exclusiveMinimum: 0, default: 0.004166666666666667, description: s, fixed physics step (1/240)}
  solver_iterations: {type: integer, minimum: 1, default: 150, description: Bullet solver iterations per step}
  clearance: {type: number, minimum: 0, default: 0.003, description: m, pad-to-contact gap before closing}
  approach_tolerance: {type: number, minimum: 0, default: 0.0005, description: m, start-pose overlap counted as a collision on approach}
  close_speed: {type: number, exclusiveMinimum: 0, default: 0.03, description: m/s, finger closing speed}
  close_time: {type: number, exclusiveMinimum: 0, default: 0.15, description: s, closing (gravity off, as if on a support)}
  settle_time: {type: number, minimum: 0, default: 0.1, description: s, gravity on, before lifting}
  lift_height: {type: number, minimum: 0, default: 0.1, description: m}
  lift_time: {type: number, exclusiveMinimum: 0, default: 1.0, description: s, cosine profile}
  hold_time: {type: number, minimum: 0, default: 0.5, description: s}
  shake_amplitude: {type: number, minimum: 0, default: 0.0, description: m, vertical shake after the hold}
  shake_frequency: {type: number, exclusiveMinimum: 0, default: 2.0, description: Hz}
  shake_time: {type: number, minimum: 0, default: 0.0, description: s, 0 = no shake}
  max_slip: {type: number, exclusiveMinimum: 0, default: 0.01, description: m, COM displacement relative to the palm that counts as slipped}
  max_rotation_deg: {type: number, exclusiveMinimum: 0, default: 15.0, description: object rotation relative to the palm that counts as slipped}
  finger_mass: {type: number, exclusiveMinimum: 0, default: 0.05, description: kg}
  coacd_threshold: {type: number, exclusiveMinimum: 0, default: 0.1, description: coacd concavity threshold}
  coacd_max_hulls: {type: integer, minimum: -1, default: 16, description: hulls per part, -1 unlimited}
  coacd_resolution: {type: integer, minimum: 100, default: 500, description: coacd sampling resolution of the concavity metric}
  coacd_mcts_iterations: {type: integer, minimum: 1, default: 8, description: coacd cutting-plane search iterations}
  coacd_mcts_nodes: {type: integer, minimum: 1, default: 10, description: coacd child nodes per expansion}
  coacd_mcts_max_depth: {type: integer, minimum: 1, default: 2, description: coacd cutting-plane search depth}
  coacd_merge: {type: boolean, default: false, description: coacd merges neighbouring hulls after cutting (fewer hulls for more CPU)}
  coacd_preprocess_mode: {enum: [auto, "on", "off"], default: "off", description: "coacd remeshes the part before cutting: auto = only a non-manifold one (quote on and off: YAML reads them as booleans)"}
  convex_tolerance: {type: number, minimum: 0, default: 0.01, description: a part within this volume fraction of its hull stays one hull}
