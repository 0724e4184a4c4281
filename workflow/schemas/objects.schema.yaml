type: object
additionalProperties: false
description: where objects come from
properties:
  source:
    enum: [synthetic, partnet]
    default: synthetic
    description: synthetic = the embedded procedural generator (writes PartNet data_v0 layout); partnet = real data
  partnet_root:
    type: [string, "null"]
    default: null
    description: path to PartNet's data_v0 folder (required when source is partnet); a sibling stats/ folder supplies splits
  categories:
    type: [array, "null"]
    items: {type: string}
    uniqueItems: true
    default: null
    description: keep only these categories (generator names, or PartNet model_cat matched case-insensitively); null = all
  per_category:
    type: integer
    minimum: 1
    default: 18
    description: objects per category (generated count for synthetic; at most this many for partnet)
  real_size:
    type: object
    additionalProperties: {type: number, exclusiveMinimum: 0}
    default:
      table: 1.0
      trash_can: 0.2
      chair: 0.6
      pot: 0.2
      faucet: 0.1
      storage_furniture: 1.5
      door: 1.4
      display: 0.3
      lamp: 0.2
      keyboard: 0.3
      refrigerator: 1.2
      bottle: 0.1
      hat: 0.1
      earphone: 0.1
      laptop: 0.3
      bed: 1.6
      knife: 0.1
      clock: 0.2
      bowl: 0.1
      bag: 0.3
      scissors: 0.1
      mug: 0.1
      dishwasher: 1.1
      microwave: 0.7
      vase: 0.25
    description: >
      metres; PartNet meshes are unit-normalised, so each is scaled so its largest bounding-box
      extent equals its category's real size (the authors kept this table but never applied it).
      Keys are lower_snake_case categories. Defaults are the authors' table, except earphone
      (0.01 there, a typo for a ~10 cm headset), knife (their cutting_instrument), door (door_set)
      and vase (absent there).
  default_real_size:
    type: number
    exclusiveMinimum: 0
    default: 0.2
    description: metres, for PartNet categories missing from real_size
if:
  properties: {source: {const: partnet}}
then:
  properties:
    partnet_root: {type: string, minLength: 1, description: required when source is partnet}
