type: object
additionalProperties: false
description: grasp-pair inference from the bridge network
properties:
  checkpoint: {enum: [best, last], default: best}
  n_anchors: {type: integer, minimum: 1, default: 20, description: anchors from the top of the predicted map}
  top_k: {type: integer, minimum: 1, default: 5}
  min_distance: {type: number, minimum: 0, default: 0.01, description: m, partner at least this far from the anchor (and >= gripper.min_width)}
  opposing_normal_deg: {type: number, minimum: 0, maximum: 90, default: 45.0, description: "partner needs n_i . n_j < -cos(this): no same-surface pairs"}
  anchor_spacing: {type: number, minimum: 0, default: 0.01, description: m, anchor spacing and duplicate radius for the diverse top-k}
  partner_candidates: {type: integer, minimum: 0, default: 0, description: ">0: score only this many admissible partners nearest in embedding space; 0 = all"}
  batch_size: {type: integer, minimum: 1, default: 16}
  threads: {type: integer, minimum: 1, default: 1}
