# The two analyses that retrain the network, switched on over another config (configs/paper-scale.yaml
# leaves them out; config.yaml has them on): the language-choice comparison and the data-scaling curve.
#
#   snakemake --configfile configs/paper-scale.yaml configs/analyses.yaml
features:
  language_choice:
    enabled: true
network:
  scaling:
    enabled: true
