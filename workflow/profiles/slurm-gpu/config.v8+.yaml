# Slurm workflow profile with a GPU for the two training rules: workflow/profiles/slurm plus
# `gres: gpu:1` (and a shorter runtime) on pretrain_vision and train_bridge. Everything else,
# including the documentation of each key, is in workflow/profiles/slurm/config.v8+.yaml
# (tests/test_profiles.py checks that the two files differ only there).
#
#   snakemake --workflow-profile workflow/profiles/slurm-gpu [--configfile configs/paper-scale.yaml]
#
# Add your GPU partition to both rules (slurm_partition: gpu) or pick a model (gres: gpu:a100:1).
executor: slurm
rerun-incomplete: true  # as workflow/profiles/default: a killed job is rerun, not a stop
jobs: 256                  # jobs queued at once
latency-wait: 60           # s, for shared file systems
retries: 1
rerun-incomplete: true
printshellcmds: true

default-resources:
  mem_mb: 4096
  runtime: 60
  cpus_per_task: 1

set-resources:
  generate_objects:        # one job writes every synthetic object (paper scale: 28,611)
    mem_mb: 4096
    runtime: 240
    cpus_per_task: 1
  read_objects:
    mem_mb: 4096
    runtime: 30
    cpus_per_task: 1
  merge_objects:
    mem_mb: 2048
    runtime: 15
    cpus_per_task: 1
  sample_materials:
    mem_mb: 2048
    runtime: 15
    cpus_per_task: 1
  plot_dataset_stats:
    mem_mb: 4096
    runtime: 30
    cpus_per_task: 1
  sample_clouds:
    mem_mb: 4096
    runtime: 30
    cpus_per_task: 1
  label_grasps:            # ~0.13 s per instance on one core
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  plot_affordance_maps:
    mem_mb: 2048
    runtime: 15
    cpus_per_task: 1
  summarise_instances:     # rules backend; the local LLM backend needs ~4 GB and hours per shard
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  split_instances:
    mem_mb: 4096
    runtime: 30
    cpus_per_task: 1
  judge_hard_set:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  pretrain_vision:
    mem_mb: 16384
    runtime: 240
    cpus_per_task: 1
    gres: gpu:1
  extract_vision:
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  extract_language:        # SmolLM2-135M in fp32
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  encode_neutral_sentence:
    mem_mb: 4096
    runtime: 30
    cpus_per_task: 1
  probe_features:
    mem_mb: 16384
    runtime: 120
    cpus_per_task: 1
  train_bridge:            # every shard's features in memory (CUDA: on the GPU)
    mem_mb: 32768
    runtime: 480
    cpus_per_task: 1
    gres: gpu:1
  predict_grasps:
    mem_mb: 32768
    runtime: 240
    cpus_per_task: 1
  rank_analytical:
    mem_mb: 2048
    runtime: 30
    cpus_per_task: 1
  rank_physics_blind:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  rank_contact_graspnet:   # ~25 s per object, evaluation.contact_graspnet.max_objects in all
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  build_tsdf:              # VGN baseline: PyBullet depth renders fused into TSDFs
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  decompose_objects:       # coacd per part, ~1-10 s per object, once per shard
    mem_mb: 4096
    runtime: 240
    cpus_per_task: 1
  evaluate_scenarios:      # Table IV-sim: 30 instances, ~10 min on one core (Contact-GraspNet dominates)
    mem_mb: 8192
    runtime: 120
    cpus_per_task: 1
  train_vgn:               # ~14 s per epoch per 300 objects on 2 cores; paper scale ~1,300 s
    mem_mb: 16384
    runtime: 720
    cpus_per_task: 1
  predict_vgn:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  simulate_grasps:         # PyBullet, ~20 trials/s plus one cold convex decomposition per object
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  merge_trials:
    mem_mb: 2048
    runtime: 15
    cpus_per_task: 1
  plot_affordance_comparison:   # a few instances' maps; reads every shard's clouds and labels
    mem_mb: 4096
    runtime: 15
    cpus_per_task: 1
  plot_success_rates:
    mem_mb: 1024
    runtime: 5
    cpus_per_task: 1
  summarise_results:
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  profile_run:
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  probe_language:          # one LM pass over a seeded subset, then linear probes
    mem_mb: 8192
    runtime: 60
    cpus_per_task: 1
  predict_grasps_unchecked:
    mem_mb: 32768
    runtime: 240
    cpus_per_task: 1
  train_bridge_fraction:   # the scaling curve: at most half the training set each
    mem_mb: 32768
    runtime: 1440
    cpus_per_task: 1
  predict_grasps_fraction:
    mem_mb: 32768
    runtime: 240
    cpus_per_task: 1
  simulate_top1_fraction:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  plot_scaling_curve:
    mem_mb: 4096
    runtime: 10
    cpus_per_task: 1
  make_success_tables:
    mem_mb: 2048
    runtime: 15
    cpus_per_task: 1
  score_affordance_maps:
    mem_mb: 8192
    runtime: 60
    cpus_per_task: 1
