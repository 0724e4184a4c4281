# CI subset: the whole DAG on ten objects (tests/test_workflow.py), sized to stay within minutes.
shards: 1          # one shard keeps job start-up overhead low; shard invariance has its own tests
objects:
  categories: [banana, hammer, pill_bottle, mug, bottle, knife, scissors, wine_glass, pot, lamp]
  per_category: 1
materials:
  configs_per_object: 4
language:
  split:   # by object, as the default: 3 test objects, 1 validation object, 6 training objects
    train: 0.60
    val: 0.10
    test: 0.30
grasps:
  n_samples: 400
features:
  vision:
    epochs: 1
    points_per_pass: 256
network:
  epochs: 2
  force_head:
    epochs: 2
evaluation:
  contact_graspnet:
    max_objects: 1
    max_points: 4096
  challenge:
    twins_per_object: 2
vgn:
  train:
    epochs: 2
