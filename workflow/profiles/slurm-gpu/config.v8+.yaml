# Slurm workflow profile with a GPU for the two training rules: workflow/profiles/slurm plus
# `gres: gpu:1` and a runtime for one GPU on pretrain_vision and train_bridge (their memory is
# computed by the rule, as with the CPU profile: the data is held in host memory). Everything else,
# including the documentation of each key, is in workflow/profiles/slurm/config.v8+.yaml
# (tests/test_profiles.py checks that the two files differ only there).
#
#   snakemake --workflow-profile workflow/profiles/slurm-gpu [--configfile configs/paper-scale.yaml]
#
# Add your GPU partition to both rules (slurm_partition: gpu) or pick a model (gres: gpu:a100:1).
executor: slurm
jobs: 256                  # jobs queued at once
latency-wait: 60           # s, for shared file systems
retries: 1
rerun-incomplete: true  # as workflow/profiles/default: a killed job is rerun, not a stop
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
  pretrain_vision:           # mem_mb computed by the rule; runtime on one GPU
    runtime: 240
    cpus_per_task: 1
    gres: gpu:1
  extract_vision:
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  extract_language:        # SmolLM2-135M in fp32; also writes the language-choice features
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  extract_language_force_only:  # the same model on the instances only another squeeze holds
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  encode_neutral_sentence:
    mem_mb: 4096
    runtime: 30
    cpus_per_task: 1
  probe_features:            # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  train_bridge:              # mem_mb computed by the rule; runtime on one GPU
    runtime: 480
    cpus_per_task: 1
    gres: gpu:1
  predict_grasps:            # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  rank_analytical:
    mem_mb: 2048
    runtime: 30
    cpus_per_task: 1
  rank_physics_blind:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  rank_check_control:      # learning-free controls: ~1 s per test object (check_centroid)
    mem_mb: 2048
    runtime: 30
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
  # the challenge set (Table IV-sim): the test set's rules on its twins of the test objects
  make_challenge_instances:
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  summarise_challenge:     # as summarise_instances
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  label_challenge:         # ~0.08 s per twin on one core
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  select_challenge_twins:
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  extract_language_challenge:
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  predict_challenge:       # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  rank_analytical_challenge:
    mem_mb: 2048
    runtime: 30
    cpus_per_task: 1
  rank_physics_blind_challenge:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  rank_check_control_challenge:
    mem_mb: 2048
    runtime: 30
    cpus_per_task: 1
  rank_contact_graspnet_challenge:
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  predict_vgn_challenge:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  simulate_challenge:
    mem_mb: 4096
    runtime: 120
    cpus_per_task: 1
  make_challenge_table:
    mem_mb: 2048
    runtime: 15
    cpus_per_task: 1
  plot_challenge_twins:
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  make_force_test_set:
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  rank_force_methods:
    mem_mb: 2048
    runtime: 15
    cpus_per_task: 1
  simulate_force:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  train_force_head:          # a small MLP over the frozen bridge network's features
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  rank_force_learned:
    mem_mb: 4096
    runtime: 30
    cpus_per_task: 1
  label_force_pairs:
    mem_mb: 2048
    runtime: 30
    cpus_per_task: 1
  make_force_table:
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  train_vgn:                 # mem_mb and runtime computed by the rule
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
  plot_affordance_comparison:  # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  plot_success_rates:
    mem_mb: 1024
    runtime: 5
    cpus_per_task: 1
  plot_grasps_on_map:      # one instance's cloud, maps and top-1 pairs
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  render_rule_graph:       # a nested `snakemake --rulegraph` (the DAG built once more) and its drawing
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  summarise_results:
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  profile_run:
    mem_mb: 2048
    runtime: 10
    cpus_per_task: 1
  probe_language:            # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  predict_grasps_unchecked:  # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  predict_grasps_val:        # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  predict_grasps_counterfactual:  # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  simulate_top1_val:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  make_steering_table:
    mem_mb: 2048
    runtime: 15
    cpus_per_task: 1
  train_bridge_fraction:     # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  predict_grasps_fraction:   # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  simulate_top1_fraction:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  plot_scaling_curve:
    mem_mb: 4096
    runtime: 10
    cpus_per_task: 1
  train_bridge_choice:       # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  predict_grasps_choice:     # mem_mb and runtime computed by the rule
    cpus_per_task: 1
  simulate_top1_choice:
    mem_mb: 4096
    runtime: 60
    cpus_per_task: 1
  compare_language_choices:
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
