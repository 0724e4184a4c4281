# Your own meshes, on the shipped example folder (examples/meshes: ten objects in different layouts,
# formats, units and up axes, listed by its manifest.csv, and one unreadable file that becomes a
# recorded reject). Sized like the CI subset so that it runs in minutes on 2 cores:
#   bash scripts/reproduce.sh --configfile configs/example-meshes.yaml
# For your own folder, copy this file and change objects.meshes.root (and drop the small sizes).
shards: 1
objects:
  source: meshes
  categories: null   # every category of the folder
  meshes:
    root: examples/meshes   # relative to the working directory; <root>/manifest.csv lists the objects
materials:
  configs_per_object: 4
language:
  split: {train: 0.60, val: 0.10, test: 0.30}   # by object: 3 test objects, 1 validation, 6 training
grasps:
  n_samples: 400
features:
  vision: {epochs: 1, points_per_pass: 256}
  language_probe: {enabled: false}
network:
  epochs: 2
evaluation:
  contact_graspnet: {max_objects: 1, max_points: 4096}
  challenge: {twins_per_object: 2}
vgn:
  train: {epochs: 2}
