# The two analyses that retrain the network, off by default, switched on over another config: the
# language-choice comparison and the data-scaling curve. Over a finished run they add their own
# jobs and rerun none of the run's (the language-choice features are written with the default's):
#
#   bash scripts/reproduce.sh --configfile configs/analyses.yaml      # over config.yaml
#   snakemake --cores 2 --configfile configs/paper-scale.yaml configs/analyses.yaml
features:
  language_choice:
    enabled: true
network:
  scaling:
    enabled: true
