# PhyGrasp reproduction: every knob. Validated against workflow/schemas/*.schema.yaml before any
# job runs (unknown keys, wrong types and out-of-range values are refused, naming the key).
seed: 0
shards: 4          # every per-shard stage splits its work this many ways; artefacts do not depend on it
gravity: 9.81      # m/s^2, along -z

tracking:
  enabled: true
  db: results/mlflow.db
  experiment: phygrasp

objects:
  source: synthetic        # synthetic (embedded generator) | partnet
  partnet_root: null       # path to PartNet data_v0 when source is partnet
  categories: null         # null = all
  per_category: 24
  default_real_size: 0.2   # m, PartNet categories missing from objects.real_size (see the schema for the table)

materials:
  table: null              # null = bundled 36-material table
  names: null              # null = all materials
  configs_per_object: 8
  distinct_per_instance: true
  preference_fraction: 0.5
  fragility_force_base: 10.0   # max normal force of a level-L part = base**L N

gripper:
  max_width: 0.14          # m
  min_width: 0.0           # m
  grip_force: 20.0         # N per finger, force-controlled squeeze
  contact_radius: 0.01     # m, soft-finger pad radius
