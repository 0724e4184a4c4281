"""PhyGrasp reproduction: the science as a plain library, one module or package per stage.

Stages (each importable and testable without Snakemake):
    objects    part-segmented objects: synthetic generator (PartNet data_v0 layout) and reader
    materials  material table, per-instance sampling and rigid-body physics
    tracking   MLflow helper shared by every stage
    schemas    every Parquet schema, defined once
"""

__version__ = "0.1.0"
