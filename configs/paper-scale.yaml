# Paper scale (PhyGrasp §III: 193,856 instances of 28,599 objects), as an override of ./config.yaml:
#
#   snakemake --configfile configs/paper-scale.yaml [--workflow-profile workflow/profiles/slurm]
#
# Objects come from the embedded generator. With real PartNet on disk, add
#   --config objects='{source: partnet, partnet_root: /path/to/data_v0}'
# (per_category is then an upper bound; PartNet's own categories and counts decide the total).
#
# 256 shards of ~112 objects and ~1,118 sampled instances each (the default config's 4 shards hold
# 51 objects and 2,448 instances each), so the Slurm profile's fixed per-rule resources, sized for
# both, hold at either scale, and the DAG grows with shards (about 60 jobs per shard), not with
# objects.
shards: 256

objects:
  source: synthetic
  per_category: 1683       # ceil(28,599 / 17 categories) -> 28,611 objects

materials:
  # 28,611 x 10 = 286,110 sampled instances. On the default config 66.5% of sampled instances get
  # labels (6,510 of 9,792; the rest are too_few_positives rejects), so ~190,000 labelled
  # instances result, the paper's 193,856 within 2%. (7 configs would give 200,277 sampled but
  # only ~133,000 labelled.)
  configs_per_object: 10

language:
  split:
    by: instance           # as the paper
    train: 0.8968306       # 173,856 / 193,856
    val: 0.0515847         #  10,000 / 193,856
    test: 0.0515847        #  10,000 / 193,856
  hard_set:
    fraction: 0.037        # 370 of the 10,000 test instances

features:
  vision:
    # the paper's encoders were pretrained on fixed-size datasets, not on PhyGrasp's objects: the
    # segmenter on ShapeNetPart (12,137 training shapes), the classifier on ModelNet40 (9,843);
    # ours pretrain on a seeded subset of that size instead of all ~25,700 training objects
    # (bench/RESULTS.md gives both projections from the last default run; docs/cluster.md)
    max_pretrain_objects: 12137
  # the language-choice comparison and the data-scaling curve (off by default) retrain the network
  # (bench/RESULTS.md gives this DAG's projected core-hours without and with them, from the last
  # default run); they explain the default run's small-data results, and the paper has neither.
  # configs/analyses.yaml, given after this file, runs them.

network:
  epochs: 40               # the authors' (config.yaml sets 14 for its 5,729 training instances)

evaluation:
  force:
    # Table V's instances likewise: every force-labelled instance of every test object (up to 16
    # each) would be ~85,000, each tried once per row; 100 objects give about 2.4x the default
    # run's 41 test objects' instances
    max_objects: 100
  challenge:
    # Table IV-sim's twins come from a seeded subset of the ~8,500 test objects: all of them would
    # make ~1.4 million challenge instances (3 patterns x 28 twin pairs each), seven times the
    # labelled dataset. 100 objects give 2.4x the twins of the default run's 41 test objects
    # (intervals about 1.6x narrower)
    max_objects: 100
