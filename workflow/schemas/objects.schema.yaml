type: object
additionalProperties: false
description: where objects come from
properties:
  source:
    enum: [synthetic, partnet, meshes]
    default: synthetic
    description: synthetic = the embedded procedural generator (writes PartNet data_v0 layout); partnet = real data; meshes = a folder of mesh files (objects.meshes)
  partnet_root:
    type: [string, "null"]
    default: null
    description: path to PartNet's data_v0 folder (required when source is partnet); a sibling stats/ folder supplies splits
  meshes:
    type: object
    additionalProperties: false
    description: >
      source meshes: a folder of OBJ / PLY / STL / OFF / GLB / glTF files, <category>/<name>.<ext> (one file per
      object) or <category>/<name>/<part>.<ext> (one file per part), or listed by a manifest CSV
      (phygrasp.objects.meshes). The manifest may override units, up, parts and real_size per object.
    properties:
      root:
        type: [string, "null"]
        default: null
        description: the folder (required when source is meshes)
      manifest:
        type: [string, "null"]
        default: null
        description: "CSV with columns path, category and optionally part_names (;-separated), units, up, parts, real_size; null = <root>/manifest.csv when it exists, else categories are the folder names"
      parts:
        enum: [groups, components]
        default: groups
        description: the parts of a one-file object; groups = its geometries (OBJ o/g groups, glTF nodes), components = its connected components
      units:
        enum: [auto, m, cm, mm, real_size]
        default: auto
        description: "file units; auto = mm when the bounding-box diagonal exceeds 5, else m (as phygrasp predict); real_size = rescale the largest extent to the category's objects.real_size (else default_real_size). A manifest real_size always rescales"
      up:
        enum: [auto, z, y]
        default: auto
        description: the files' up axis; auto = y for glTF / GLB (y-up by specification), z for the other formats
  categories:
    type: [array, "null"]
    items: {type: string}
    uniqueItems: true
    default: null
    description: keep only these categories (generator names, or PartNet / meshes categories matched case-insensitively); null = all
  per_category:
    type: integer
    minimum: 1
    default: 18
    description: objects per category (generated count for synthetic; at most this many for partnet and meshes)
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
    description: metres, for PartNet (or meshes with units real_size) categories missing from real_size
allOf:
  - if:
      properties: {source: {const: partnet}}
    then:
      properties:
        partnet_root: {type: string, minLength: 1, description: required when source is partnet}
  - if:
      properties: {source: {const: meshes}}
    then:
      properties:
        meshes:
          properties:
            root: {type: string, minLength: 1, description: required when source is meshes}
