# CI subset: the whole DAG on ten objects (see scripts/test.sh / tests/test_workflow.py).
shards: 2
objects:
  categories: [banana, hammer, pill_bottle, mug, bottle, knife, scissors, wine_glass, pot, lamp]
  per_category: 1
materials:
  configs_per_object: 4
