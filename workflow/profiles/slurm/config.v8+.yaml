# Slurm workflow profile for the official executor plugin (snakemake-executor-plugin-slurm 2.8.0):
#
#   (the plugin is pinned in pyproject.toml and installed by scripts/setup.sh)
#   snakemake --workflow-profile workflow/profiles/slurm [--configfile configs/paper-scale.yaml]
#
# Every key is a snakemake command-line option; only `executor: slurm` needs the plugin (the
# resources are plain Snakemake resources that the plugin maps to sbatch: mem_mb -> --mem,
# runtime (minutes) -> --time, cpus_per_task -> --cpus-per-task, slurm_partition -> -p,
# slurm_account -> -A, gres -> --gres). Set your site's account and partition with
#   --default-resources slurm_account=abc slurm_partition=cpu
# (this replaces default-resources below, which no rule needs: every rule's mem_mb, runtime and
# cpus_per_task are set here or by the rule itself) or edit default-resources in a copy of this file.
# For a GPU on train_bridge and pretrain_vision use workflow/profiles/slurm-gpu instead (same
# file plus `gres: gpu:1` on those two rules; network.device: auto picks CUDA when present).
#
# Sizes. The heavy rules, those that hold every shard's data (pretrain_vision, probe_features,
# probe_language, train_bridge, predict_grasps and their copies, train_vgn,
# plot_affordance_comparison), compute mem_mb and runtime from the run's object and instance
# counts (JOB_SIZES in workflow/rules/common.smk: each rule's model and the numbers it comes from):
# 0.5-1.8 GB each on the ten-object config, at most 2.8 GB on the default config, and at paper
# scale 4-113 GB (train_bridge 113 GB, predict_grasps 79, train_vgn 48, probe_features 35). They are
# listed below without mem_mb / runtime, which would replace the computed values. Give the memory
# one job can get on your nodes as `--config max_mem_mb=20000`: a larger computed request is
# lowered to it, and a rule whose modelled peak exceeds it stops the run before any job starts,
# naming the rule and what it needs. A retry (retries: 1) asks for twice the memory and time,
# within that limit.
# The other rules have fixed sizes (at most 8 GB, which max_mem_mb does not lower), for <= ~2,500
# sampled instances and ~115 objects per shard, which holds for the default config (51 objects and
# 2,448 instances per shard) and configs/paper-scale.yaml (~112 objects and ~1,118 instances per
# shard); peak RSS <= 1.3 GB per job on the default config. Measured there (6b2f1cb's default run,
# a slow shared 2-core machine): label_grasps 280-360 CPU-s per shard, extract_language 230-270,
# read_objects and sample_clouds <= 6 s; their runtimes carry a >= 10x margin.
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
  pretrain_vision:           # mem_mb and runtime computed by the rule
    cpus_per_task: 1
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
  train_bridge:              # mem_mb and runtime computed by the rule
    cpus_per_task: 1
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
