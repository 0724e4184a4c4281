type: object
additionalProperties: false
description: frozen-encoder features (phygrasp.features)
properties:
  vision:
    type: object
    additionalProperties: false
    description: PointNeXt-S (official openpoints code) segmenter (local feature = its width, 64-d by default) and classifier (global 1024-d)
    properties:
      seg_model: {type: string, enum: [pointnext_s, pointnext_s_partseg], default: pointnext_s, description: "segmenter architecture; pointnext_s = BaseSeg with an unconditioned decoder (width 64); pointnext_s_partseg = the official ShapeNetPart BasePartSeg (cfgs/shapenetpart/pointnext-s.yaml, width 32), whose decoder takes the category id from seg_category_ids"}
      seg_checkpoint: {type: [string, "null"], default: null, description: official openpoints PointNeXt-S segmenter .pth matching seg_model and seg_width; with cls_checkpoint set no pretraining runs}
      cls_checkpoint: {type: [string, "null"], default: null, description: official openpoints ModelNet40 PointNeXt-S .pth}
      seg_width: {type: [integer, "null"], minimum: 8, default: null, description: segmenter width (local feature size); null = seg_model's (64 as the paper; 32 for pointnext_s_partseg)}
      cls_width: {type: [integer, "null"], minimum: 8, default: null, description: classifier width (global feature = 16 x width); null = 64 (1024-d)}
      input_up_axis: {type: string, enum: [z, y], default: z, description: "the up axis the networks expect (our clouds are z-up); z = our own pretrained models; y = openpoints' official ShapeNetPart / ModelNet40 checkpoints, trained y-up: clouds and normals are rotated to y-up (the inverse of the PartNet reader's rotation) and the height channel comes from y. pretrain_vision records it; extraction from its folder uses the recorded axis"}
      points_per_pass: {type: integer, minimum: 64, default: 512, description: points per forward pass (training and extraction)}
      epochs: {type: integer, minimum: 1, default: 3, description: pretraining epochs (each model)}
      max_pretrain_objects: {type: [integer, "null"], minimum: 1, default: null, description: "pretraining learns from at most this many training objects, a seeded subset (keyed on seed and object id); null = all of them. The paper's encoders were pretrained on fixed-size datasets (ModelNet40's 9,843 and ShapeNetPart's 12,137 training shapes), not on the grasp dataset; configs/paper-scale.yaml sets ShapeNetPart's count"}
      batch_size: {type: integer, minimum: 1, default: 16}
      lr: {type: number, exclusiveMinimum: 0, default: 0.001}
      weight_decay: {type: number, minimum: 0, default: 0.0001}
      scale_range: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 2, maxItems: 2, default: [0.8, 1.2], description: anisotropic scaling augmentation}
      jitter_sigma: {type: number, minimum: 0, default: 0.001}
      jitter_clip: {type: number, minimum: 0, default: 0.005}
      extract_batch_size: {type: integer, minimum: 1, default: 1, description: "point subsets of points_per_pass per extraction forward pass, rounded down to whole objects (at least one). Up to cloud points / points_per_pass (1 always) puts one object in a pass: an object's features are then the same bits whatever shards (tests/test_features_vision.py), and on 2,048-point clouds this takes about half the CPU of 16 (bench/bench_features.py --part vision --threads 1 --extract-batch-size 1 against 16). With several objects in a pass an object's features depend on the others in the last bits (float summation order), so another shards count gives other bits"}
      threads: {type: integer, minimum: 1, default: 1, description: "torch CPU threads (1: on few cores, parallel jobs use them better; the rules declare 1 thread)"}
      seg_category_ids:
        type: object
        additionalProperties: {type: integer, minimum: 0}
        description: "our category -> ShapeNetPart category index, the part decoder's input (seg_model pointnext_s_partseg only); a given mapping replaces this default whole; an object whose category is missing is an error"
        default: {airplane: 0, bag: 1, cap: 2, car: 3, chair: 4, earphone: 5, guitar: 6, knife: 7, lamp: 8, laptop: 9, motorbike: 10, mug: 11, pistol: 12, rocket: 13, skateboard: 14, table: 15}
  language:
    type: object
    additionalProperties: false
    description: hidden state of a causal LM, pooled over the text's tokens
    properties:
      model_path: {type: [string, "null"], default: null, description: null = bundled SmolLM2-135M-Instruct; any local HF model folder or .gguf (e.g. Llama-2-7B)}
      layer: {type: [integer, "null"], minimum: 0, default: null, description: hidden_states index (0 = embeddings); null = the paper's relative depth 20/32 (19 of SmolLM2's 30 blocks)}
      batch_size: {type: integer, minimum: 1, default: 16, description: "texts per forward pass, length-sorted and right-padded. A text's feature depends on its batch-mates in the last bits (float summation order), so another shards count gives other bits; 1 gives the same bits whatever shards (tests/test_features_language.py) at 1.2-1.8x the CPU per text (bench/bench_features.py --part language --threads 1 --batch-size 1 against 8)"}
      pooling: {type: string, enum: [mean, last], default: mean, description: "one feature from a text's token states: mean over its tokens, or the last token's state (with causal attention the only one that has read the whole text); recorded in the files' metadata as mean_nonpad / last_nonpad"}
  language_probe:
    type: object
    additionalProperties: false
    description: "linear probes (probe_language) of the part the language summary names as most fragile, densest and preferred, from the features of a sweep of layers and poolings and from the pipeline's feature; results/features/language_probe.{csv,md}"
    properties:
      enabled: {type: boolean, default: true, description: include probe_language in the default targets}
      max_instances: {type: integer, minimum: 2, default: 300, description: "train + test instances whose summaries the sweep encodes (a seeded subset, half of it test instances where there are enough; a few minutes on one core for SmolLM2, mostly the probe fits); the pipeline's feature is probed on all of them"}
      layers: {type: array, items: {type: integer, minimum: 0}, minItems: 1, uniqueItems: true, default: [6, 19, 30], description: "hidden_states indices swept (0 = embeddings, at most the model's block count: SmolLM2 has 30); the configured features.language layer is always added"}
      poolings: {type: array, items: {type: string, enum: [mean, last]}, minItems: 1, uniqueItems: true, default: [mean, last], description: poolings swept (as features.language.pooling); the configured one is always added}
  language_choice:
    type: object
    additionalProperties: false
    description: "the full network retrained on the language feature of other layers and poolings, top-1 simulated and its maps scored on the same test set beside the main run's full and no_language models: the full-vs-w/o-language gap of each choice (compare_language_choices); results/tables/language_choice.{csv,md}"
    properties:
      enabled: {type: boolean, default: false, description: "include compare_language_choices in the targets (it needs the full and no_language variants); off by default, an analysis beside the paper's tables that retrains the network: configs/analyses.yaml switches it on over a finished run without rerunning any of it"}
      choices: {type: array, items: {type: string, pattern: "^[0-9]+-(mean|last)$"}, minItems: 1, uniqueItems: true, default: ["19-last", "6-mean"], description: "<layer>-<pooling> of each retrained model (as features.language.layer and pooling); the configured feature is the main run's. extract_language writes every choice's feature in the same pass of the model as the configured one, so changing the choices reruns the language features (the configured feature comes out bit for bit the same)"}
  probe:
    type: object
    additionalProperties: false
    properties:
      points_per_object: {type: integer, minimum: 1, default: 64, description: cloud points per object in the part-separation probe}
