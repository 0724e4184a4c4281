# The ten-object CI subset read from a folder of mesh files: layered on tests/ten_objects.yaml by
# tests/test_workflow.py, which writes the folder (tests/mesh_folder.py) into the run's directory.
objects:
  source: meshes
  categories: null   # the folder's own ten categories, and one broken file (a reject)
  meshes:
    root: scans      # relative to the working directory; its manifest.csv lists the objects
# Extras that do not depend on where the objects came from stay with the ten-object run.
features:
  language_probe: {enabled: false}
evaluation:
  compare_pair_check: false
tracking:
  enabled: false
