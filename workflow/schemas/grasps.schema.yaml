type: object
additionalProperties: false
description: analytical grasp labels (docs/force-model.md)
properties:
  n_points: {type: integer, minimum: 16, default: 2048, description: surface cloud points per object}
  n_samples: {type: integer, minimum: 1, default: 1000, description: candidate first contacts sampled per instance}
  max_pairs: {type: integer, minimum: 1, default: 200, description: positives kept, and negatives kept, per instance (a random subset)}
  min_positives: {type: integer, minimum: 0, default: 10, description: instances with fewer feasible candidates are rejected}
  affordance_sigma_rel: {type: number, exclusiveMinimum: 0, default: 0.05, description: Gaussian sigma of the affordance map as a fraction of the bounding-box diagonal}
  disturbance_tilt_deg: {type: number, minimum: 0, maximum: 90, default: 10.0, description: gravity is also resisted tilted by +-this about x and y (the shake); 0 = gravity only}
  pad_fit_tolerance: {type: number, minimum: 0, default: 0.0005, description: "m, how far a finger pad touching its contact may overlap the surface elsewhere (deeper -> pad_collision; the simulator refuses the same overlap on approach)"}
  screen: {type: boolean, default: true, description: exact analytic screens decide candidates without a solve where they prove the outcome (false = solve every SOCP; same labels)}
  negative_mix:
    type: object
    additionalProperties: false
    description: "negatives kept per instance by reason group, as weights of max_pairs (a group short of candidates leaves its share to the others, in this order; weight 0 = never). force = failed the force check (force_infeasible, grip_force_exceeded, fragility_exceeded); the rest are geometric rejects, so the pair classifier also sees the geometries the labels exclude"
    properties:
      force: {type: number, minimum: 0, default: 0.5}
      pad_collision: {type: number, minimum: 0, default: 0.2}
      not_antipodal: {type: number, minimum: 0, default: 0.2}
      too_wide: {type: number, minimum: 0, default: 0.1}
    minProperties: 1
  solver_max_iter: {type: integer, minimum: 1, default: 100, description: clarabel iteration cap per solve}
  solver_time_limit_s: {type: number, exclusiveMinimum: 0, default: 30.0, description: clarabel time limit per solve (generous, so labels never depend on machine load)}
  n_figures: {type: integer, minimum: 0, default: 6, description: instances drawn in results/figures/affordance_maps/}
