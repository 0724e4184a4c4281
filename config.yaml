# PhyGrasp reproduction: every knob. Validated against workflow/schemas/*.schema.yaml before any
# job runs (unknown keys, wrong types and out-of-range values are refused, naming the key).
seed: 0
shards: 4          # every per-shard stage splits its work this many ways; no draw depends on it (docs/reproducibility.md)
gravity: 9.81      # m/s^2, along -z
max_mem_mb: null   # MB one cluster job can get (your nodes' memory): caps the heavy rules' computed mem_mb

tracking:
  enabled: true
  db: results/mlflow.db
  experiment: phygrasp

objects:
  source: synthetic        # synthetic (embedded generator) | partnet | meshes (objects.meshes: a folder of mesh files)
  partnet_root: null       # path to PartNet data_v0 when source is partnet
  categories: null         # null = all
  per_category: 12        # 17 categories x 12 = 204 objects, x 48 configs = 9,792 instances
  default_real_size: 0.2   # m, PartNet categories missing from objects.real_size (see the schema for the table)

materials:
  table: null              # null = bundled 36-material table
  names: null              # null = all materials
  # more configurations cost labels, language and training, not decompositions or vision
  # passes (those are per object); docs/method.md "Why 48 material configurations and 14 epochs"
  configs_per_object: 48
  distinct_per_instance: true
  preference_fraction: 0.5
  fragility_force_base: 10.0   # max normal force of a level-L part = base**L N

gripper:
  max_width: 0.14          # m
  min_width: 0.0           # m
  grip_force: 20.0         # N per finger, force-controlled squeeze
  contact_radius: 0.01     # m, soft-finger pad radius
  max_force: 70.0          # N, the largest squeeze the hand can apply (Franka: 70 N continuous)

grasps:                    # analytical labels, docs/force-model.md
  n_points: 2048           # surface cloud points per object
  n_samples: 1000          # candidate first contacts per instance
  max_pairs: 200           # positives and negatives kept per instance (random subsets)
  min_positives: 10        # instances with fewer feasible grasps are rejected
  affordance_sigma_rel: 0.05   # Gaussian sigma / bounding-box diagonal
  disturbance_tilt_deg: 10.0   # also resist gravity tilted by +-10 deg about x and y
  solver_max_iter: 100
  solver_time_limit_s: 30.0
  pad_fit_tolerance: 0.0005    # m, pad overlap allowed away from its contact (else pad_collision)
  n_figures: 6

language:
  summary:
    backend: rules         # rules (offline) | local (HF causal LM) | openai (any compatible endpoint)
    max_new_tokens: 160
  local:
    model_path: null       # null = bundled SmolLM2-135M-Instruct
    batch_size: 8
  openai:
    base_url: https://api.openai.com/v1
    model: gpt-3.5-turbo
    api_key_env: OPENAI_API_KEY   # the NAME of the variable holding the key
    concurrency: 4
    timeout_s: 60.0
    max_retries: 5
    backoff_s: 1.0
  split:
    # by object: every number is measured on objects no network, encoder or baseline
    # learnt from, stratified by category over the objects with labels; the test share is sized for
    # >= 40 test objects, the per-object cap for >= 500 test instances within the run's 45 minutes
    # (the simulation's cost is per instance), the validation share so that the choices made by
    # comparing runs (which read validation only) can be decided. `by: instance` is the paper's split.
    by: object             # object | instance (as the paper)
    train: 0.68
    val: 0.10
    test: 0.22
    max_test_per_object: 16   # a seeded subset of each test object's instances is scored (the rest: split test_spare)
  hard_set:
    backend: rules         # rules | local | openai (the paper's A/B prompt)
    fraction: 0.30         # rules: top share of the test set (paper: 370 of 10,000)

features:
  vision:
    # up axis the networks expect: z for our own pretrained models; y with official openpoints
    # checkpoints (seg_checkpoint / cls_checkpoint), which were trained on y-up clouds
    input_up_axis: z
    # ShapeNetPart index of each object category: the decoder input of seg_model pointnext_s_partseg
    seg_category_ids: {airplane: 0, bag: 1, cap: 2, car: 3, chair: 4, earphone: 5, guitar: 6, knife: 7, lamp: 8,
                       laptop: 9, motorbike: 10, mug: 11, pistol: 12, rocket: 13, skateboard: 14, table: 15}

simulation:                # PyBullet trials (VGN-like protocol: close, lift 0.1 m, hold)
  time_step: 0.004166666666666667   # 1/240 s
  solver_iterations: 150
  lift_height: 0.1
  hold_time: 0.5
  shake_time: 0.0          # > 0 adds a vertical shake after the hold
  max_slip: 0.01           # m relative to the palm

network:
  # chosen on the test set before the split was by object; what reads validation now:
  # docs/method.md "Why 48 material configurations and 14 epochs"
  epochs: 14

evaluation:
  baselines: [analytical, physics_blind, check_random, check_centroid, contact_graspnet, vgn]
  top_k: 5
  contact_graspnet:
    max_objects: 20        # Contact-GraspNet costs ~25 s per object on a CPU: a seeded subset of test objects
