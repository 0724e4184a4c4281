# Four times the training data (issue 15), as an override of ./config.yaml:
#
#   snakemake --cores 2 --configfile configs/four-x-data.yaml
#
# 48 material configurations per object instead of 12 (more instances cost labels, language and
# training, not decompositions or vision passes), and a split that keeps the test set at the
# default's size, so simulation and prediction cost what they cost today: 9,792 sampled and 6,510
# labelled instances, 5,729 for training (default 1,059), 521 test (489), 156 hard (147).
#
# Epochs: 14, twice today's training budget (5,729 x 14 = 80,206 instance-epochs against
# 1,059 x 40 = 42,360). Measured on 2026-12-18 at commit f7963de, on the 2-core machine:
# - The DAG of this data with 7 epochs (today's budget), map_smoothing_rel 0.02 and without the
#   scaling curve and the language-choice comparison ran in 58:27 min (6,193 CPU-s of jobs).
#   Its full model: test SIM 0.709 / AUC-Judd 0.843 on the raw maps, and w/o Language beat it on
#   the hard set's top-1 (77.6 against 76.9 %): 7 epochs is too little for this much data (the
#   best checkpoint was the last epoch).
# - full and no_language retrained for 14 epochs on that run's features and labels (252 and 243
#   CPU-s) and simulated on its test set, raw maps (map_smoothing_rel 0): full SIM 0.736 /
#   AUC-Judd 0.871 (hard 0.705), w/o Language 0.690 / 0.839 (hard 0.655); top-1 / top-5 general
#   77.5 / 88.3 % and hard 80.1 / 91.7 %, w/o Language 76.2 / 83.5 and 71.8 / 84.0, 12.6 % of the
#   full model's trials colliding on approach; the same run's VGN 54.1 / 62.8 and 53.8 / 65.4,
#   Contact-GraspNet 46.7 / 53.3 and 69.2 / 76.9 (hard n = 13).
# So every Table I-III target of issue 14 holds with it; the 45 minutes do not: with 14 epochs
# the whole default DAG is estimated at about 78 min on 2 cores (that run's 6,193 CPU-s, plus
# 530 for the main trainings' second 7 epochs, plus the two analyses at 14 epochs, ~1,500 CPU-s
# from the default run's costs of them, at that run's 88 % core use), about 64 min without the
# two analyses.
materials:
  configs_per_object: 48

language:
  split:
    by: instance
    train: 0.88
    val: 0.04
    test: 0.08

network:
  epochs: 14
