$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  PhyGrasp workflow configuration. Each stage section's schema lives in its own file
  (named by `$section`); phygrasp.config inlines them. Every key has a default.
type: object
additionalProperties: false
properties:
  seed:
    type: integer
    minimum: 0
    default: 0
    description: master seed; every random draw is keyed on (seed, what is drawn)
  shards:
    type: integer
    minimum: 1
    maximum: 100000
    default: 4
    description: number of shards for every per-shard stage; no random draw depends on it (the language features can move in their last bits, their batches change)
  gravity:
    type: number
    exclusiveMinimum: 0
    default: 9.81
    description: m/s^2, along -z of the object frame
  max_mem_mb:
    type: [integer, "null"]
    minimum: 1
    default: null
    description: >
      MB of memory one cluster job can get (Slurm: the RealMemory of the partition's largest node,
      `sinfo -o "%P %m"`, less what the site keeps back); null = no limit. Read only by the heavy
      rules' computed mem_mb (workflow/rules/common.smk), so it never changes an artefact or reruns
      a job: a computed request above it asks for exactly this much, and a rule whose modelled peak
      is above it stops the run before any job starts, naming the rule, its need and the data it holds
  tracking:
    $section: tracking.schema.yaml
  objects:
    $section: objects.schema.yaml
  materials:
    $section: materials.schema.yaml
  gripper:
    $section: gripper.schema.yaml
  grasps:
    $section: grasps.schema.yaml
  language:
    $section: language.schema.yaml
  simulation:
    $section: simulation.schema.yaml
  features:
    $section: features.schema.yaml
  network:
    $section: network.schema.yaml
  inference:
    $section: inference.schema.yaml
  evaluation:
    $section: evaluation.schema.yaml
  vgn:
    $section: vgn.schema.yaml
