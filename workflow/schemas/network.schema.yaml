type: object
additionalProperties: false
description: the PhyGrasp bridge network (phygrasp.network) and its training
properties:
  variants:
    type: array
    items: {enum: [full, no_local, no_global, no_language]}
    uniqueItems: true
    minItems: 1
    default: [full, no_local, no_global, no_language]
    description: variants trained and evaluated (full + the paper's ablations)
  device: {enum: [auto, cpu, cuda], default: auto, description: auto = CUDA when present}
  epochs: {type: integer, minimum: 1, default: 40, description: "training epochs (the authors: 40; on the default data 40 beat 20 on the validation split: SIM 0.707 vs 0.679, AUC-Judd 0.879 vs 0.836, pair AUC 0.80 vs 0.78)"}
  batch_size: {type: integer, minimum: 1, default: 64, description: instances per step}
  lr: {type: number, exclusiveMinimum: 0, default: 0.001, description: Adam (max) learning rate}
  onecycle: {type: boolean, default: true, description: OneCycle schedule}
  weight_decay: {type: number, minimum: 0, default: 0.0}
  delta_p: {type: number, minimum: 0, default: 0.4, description: positive embedding margin}
  delta_n: {type: number, minimum: 0, default: 2.0, description: negative embedding margin}
  lambda_pos: {type: number, minimum: 0, default: 2.0, description: weight of the positive part of L_emb}
  points_per_instance: {type: integer, minimum: 1, default: 128, description: cloud points per instance per step for L_g}
  pairs_per_instance: {type: integer, minimum: 1, default: 16, description: positive and negative pairs each per instance per step}
  hidden: {type: integer, minimum: 1, default: 256}
  code: {type: integer, minimum: 1, default: 128, description: language / global branch output}
  fused: {type: integer, minimum: 1, default: 64, description: fused global code broadcast per point}
  local_width: {type: integer, minimum: 1, default: 64}
  embedding: {type: integer, minimum: 1, default: 32}
  threads: {type: integer, minimum: 1, default: 1, description: torch CPU threads per job (variants train in parallel)}
  eval_batch_size: {type: integer, minimum: 1, default: 16}
  negative_reasons:
    type: [array, "null"]
    items: {enum: [force_infeasible, grip_force_exceeded, fragility_exceeded, pad_collision, not_antipodal, too_wide]}
    uniqueItems: true
    default: null
    description: "reason codes of the labelled negatives the pair classifier trains on (grasps.negative_mix decides what is kept); null = all"
  scaling:
    type: object
    additionalProperties: false
    description: "the data-scaling curve (results/tables/scaling.md, results/figures/scaling_curve.png): variants retrained on nested seeded fractions of the training set, top-1 simulated and SIM scored on the same test set; the full set is the main run's models"
    properties:
      enabled: {type: boolean, default: false, description: "include plot_scaling_curve in the targets; off by default, an analysis beside the paper's tables that retrains the network: configs/analyses.yaml switches it on over a finished run without rerunning any of it"}
      fractions:
        type: array
        items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
        uniqueItems: true
        default: [0.125, 0.25, 0.5]
      variants:
        type: array
        items: {enum: [full, no_local, no_global, no_language]}
        uniqueItems: true
        minItems: 1
        default: [full, no_language]
  force_head:
    type: object
    additionalProperties: false
    description: "the force head (phygrasp.network.force_head): a grip force per pair, trained on the force-aware labels over a frozen bridge network, towards evaluation.force's oracle force; Table V's learned rows"
    properties:
      variants:
        type: array
        items: {enum: [full, no_local, no_global, no_language]}
        uniqueItems: true
        default: [full, no_language]
        description: "variants that get a head (those not in network.variants are skipped); empty = none, Table V without learned rows"
      epochs: {type: integer, minimum: 1, default: 20, description: "training epochs; the epoch of least validation loss is kept"}
      batch_size: {type: integer, minimum: 1, default: 64, description: instances per step}
      pairs_per_instance: {type: integer, minimum: 1, default: 16, description: admissible pairs per instance per step}
      lr: {type: number, exclusiveMinimum: 0, default: 0.001, description: Adam learning rate}
      hidden: {type: integer, minimum: 1, default: 256}
      threads: {type: integer, minimum: 1, default: 1, description: torch CPU threads per job}
