"""What a finished run's DAG costs at another scale (paper scale), rule by rule, from the run's own
benchmark files: each rule's CPU seconds split into a start-up per job and a part that grows with
the work the rule does, each scaled to the target.

    run_units(results, cfg)                    -> Units of a finished run (counted in its tables)
    target_units(cfg, run)                     -> Units a config would have (the run's label yield)
    dry_run_job_counts(dry_run)                -> {rule: jobs} of a DAG, from ``snakemake -n``'s output
    project(jobs, run, target, target_jobs)    -> DataFrame: one row per rule, core-hours at the target
    projection_table(projection, run, target)  -> markdown: stage by stage, then rule by rule

A rule's work is counted in the unit named by RULE_UNITS (objects, sampled instances, labelled
instances, test objects, ...); a rule not named there (plots, tables, the capped probes, the
challenge figure) does the same work at any scale. Start-up is the cheapest job of the run
(imports, a config read: a job with almost no work), charged to every job of the target DAG. Jobs
whose cost is mostly reading every shard (predictions) are counted in labelled instances, the
larger of their two sizes, so the projection errs high rather than low.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from pathlib import Path

import pandas as pd

RULE_UNITS = {
    **dict.fromkeys(
        [
            "generate_objects",
            "read_objects",
            "merge_objects",
            "sample_clouds",
            "extract_vision",
            "build_tsdf",
            "train_vgn",
        ],
        "objects",
    ),
    **dict.fromkeys(
        ["sample_materials", "label_grasps", "summarise_instances", "plot_dataset_stats"],
        "instances",
    ),
    # extract_language encodes the labelled instances only (the rejects' features were never read)
    **dict.fromkeys(["split_instances", "probe_features", "extract_language"], "labelled"),
    **dict.fromkeys(["train_bridge", "train_bridge_fraction", "train_bridge_choice"], "train_epochs"),
    **dict.fromkeys(
        [
            "judge_hard_set",
            "rank_analytical",
            "rank_physics_blind",
            "predict_vgn",
            # inference runs on the test set: 28.0 CPU-s per job on 6,510 labelled / 521 test
            # instances (default run of cdacfa5) against 28.5 on 1,630 / 489 (a000d92's)
            "predict_grasps",
            "predict_grasps_unchecked",
            "predict_grasps_counterfactual",
            # validation is sized like the test set (a share of the labelled instances)
            "predict_grasps_val",
            "predict_grasps_fraction",
            "predict_grasps_choice",
            "rank_check_control",
            "simulate_grasps",
            "merge_trials",
            "simulate_top1_val",
            "simulate_top1_fraction",
            "simulate_top1_choice",
            "score_affordance_maps",
            "make_success_tables",
            "make_steering_table",
        ],
        "test",
    ),
    "pretrain_vision": "pretrain_objects",  # the training objects, up to features.vision.max_pretrain_objects
    "decompose_objects": "test_objects",  # only objects with a test instance are decomposed
    "rank_contact_graspnet": "cgn_objects",  # a seeded subset of the test objects
    # the challenge set: a fixed number of twins per test object, up to evaluation.challenge.max_objects
    **dict.fromkeys(
        [
            "make_challenge_instances",
            "summarise_challenge",
            "label_challenge",
            "select_challenge_twins",
            "extract_language_challenge",
            "predict_challenge",
            "rank_analytical_challenge",
            "rank_physics_blind_challenge",
            "rank_check_control_challenge",
            "predict_vgn_challenge",
            "simulate_challenge",
            "make_challenge_table",
        ],
        "challenge_objects",
    ),
    "rank_contact_graspnet_challenge": "cgn_objects",
    # Table V: the force-labelled instances of the test objects, at most so many per object and up
    # to evaluation.force.max_objects objects
    **dict.fromkeys(
        [
            "make_force_test_set",
            "rank_force_methods",
            "rank_force_learned",
            "label_force_pairs",
            "simulate_force",
            "make_force_table",
        ],
        "force_objects",
    ),
    "extract_language_force_only": "instances",  # the force-only ones: a share of the instances
    "train_force_head": "train",  # the force-labelled training instances, a fixed number of epochs
}


@dataclass(frozen=True)
class Units:
    objects: float
    instances: float  # sampled (material configurations)
    labelled: float
    train: float
    test: float
    test_objects: float
    epochs: int
    cgn_objects: float
    pretrain_objects: float
    challenge_objects: float
    force_objects: float

    @property
    def train_epochs(self) -> float:
        return self.train * self.epochs

    def of(self, unit: str | None) -> float:
        return 1.0 if unit is None else float(getattr(self, unit))


def _rows(paths) -> int:
    import pyarrow.parquet as pq

    return sum(pq.ParquetFile(p).metadata.num_rows for p in paths)


def _capped_objects(cfg: dict, stage: str, test_objects: float) -> float:
    """The test objects of an evaluation set capped by ``evaluation.<stage>.max_objects``."""
    cap = cfg["evaluation"][stage]["max_objects"]
    return test_objects if cap is None else min(cap, test_objects)


def _pretrain_objects(cfg: dict, objects: float) -> float:
    """Objects the vision encoders pretrain on: an object-level split's training share, capped."""
    train = objects * cfg["language"]["split"]["train"]
    cap = cfg["features"]["vision"]["max_pretrain_objects"]
    return train if cap is None else min(cap, train)


def run_units(results, cfg: dict) -> Units:
    """The work of the run that wrote ``results`` (objects and instances from its shard tables,
    the rest from its splits) under its validated config ``cfg``."""
    import pyarrow.parquet as pq

    results = Path(results)
    splits = pq.read_table(results / "splits" / "splits.parquet", columns=["object_id", "split"]).to_pandas()
    test_objects = splits.object_id[splits.split == "test"].nunique()
    objects = _rows(sorted((results / "objects").glob("shard-*.parquet")))
    return Units(
        objects=objects,
        instances=_rows(sorted((results / "instances").glob("shard-*.parquet"))),
        labelled=len(splits),
        train=int((splits.split == "train").sum()),
        test=int((splits.split == "test").sum()),
        test_objects=test_objects,
        epochs=cfg["network"]["epochs"],
        cgn_objects=_capped_objects(cfg, "contact_graspnet", test_objects),
        pretrain_objects=_pretrain_objects(cfg, objects),
        challenge_objects=_capped_objects(cfg, "challenge", test_objects),
        force_objects=_capped_objects(cfg, "force", test_objects),
    )


def target_units(cfg: dict, run: Units) -> Units:
    """The work of a run of the validated config ``cfg``, with ``run``'s share of sampled
    instances that get labels. Test objects: those with at least one test instance."""
    from phygrasp.objects.generator import CATEGORIES  # the categories when objects.categories is null

    objects = cfg["objects"]["per_category"] * len(cfg["objects"]["categories"] or CATEGORIES)
    instances = objects * cfg["materials"]["configs_per_object"]
    labelled = instances * run.labelled / run.instances
    split = cfg["language"]["split"]
    if split["by"] == "object":
        test_objects = objects * split["test"]
    else:
        test_objects = objects * (1 - (1 - split["test"]) ** (labelled / objects))
    return Units(
        objects=objects,
        instances=instances,
        labelled=labelled,
        train=labelled * split["train"],
        test=labelled * split["test"],
        test_objects=test_objects,
        epochs=cfg["network"]["epochs"],
        cgn_objects=_capped_objects(cfg, "contact_graspnet", test_objects),
        pretrain_objects=_pretrain_objects(cfg, objects),
        challenge_objects=_capped_objects(cfg, "challenge", test_objects),
        force_objects=_capped_objects(cfg, "force", test_objects),
    )


def dry_run_job_counts(dry_run: str) -> dict[str, int]:
    """{rule: jobs} from the job stats table of a dry run's output."""
    table = dry_run.split("Job stats:")[-1].split("Reasons:")[0]
    return {k: int(v) for k, v in re.findall(r"^([a-z_0-9]+)\s+(\d+)$", table, flags=re.M) if k != "total"}


def project(jobs: pd.DataFrame, run: Units, target: Units, target_jobs: dict[str, int]) -> pd.DataFrame:
    """One row per rule of the target DAG (``target_jobs``: {rule: jobs}, e.g. from its dry run)
    that the run measured (``jobs``: profile.read_benchmarks rows): rule, stage, unit, jobs_run,
    cpu_s_run, jobs_target, core_h_target. A rule of the target DAG that the run never ran is
    left out (no measurement to scale)."""
    startup = float(jobs.cpu_time.min())
    per_rule = (
        jobs.groupby(["rule", "stage"]).agg(jobs_run=("job", "size"), cpu_s_run=("cpu_time", "sum")).reset_index()
    )
    per_rule = per_rule[per_rule.rule.isin(target_jobs)].copy()
    per_rule["unit"] = per_rule.rule.map(RULE_UNITS)
    ratio = per_rule.unit.map(lambda unit: target.of(unit) / run.of(unit) if isinstance(unit, str) else 1.0)
    per_rule["jobs_target"] = per_rule.rule.map(target_jobs)
    work = (per_rule.cpu_s_run - per_rule.jobs_run * startup).clip(lower=0.0)
    per_rule["core_h_target"] = (per_rule.jobs_target * startup + work * ratio) / 3600
    return per_rule.sort_values("core_h_target", ascending=False, ignore_index=True)


def projection_table(projection: pd.DataFrame, run: Units, target: Units, label: str = "paper scale") -> str:
    """Markdown: the two sizes, the total, core-hours per stage and per rule."""
    sizes = (
        "| size | this run | "
        + label
        + " |\n|---|---:|---:|\n"
        + "\n".join(f"| {k} | {v:,.0f} | {asdict(target)[k]:,.0f} |" for k, v in asdict(run).items())
    )
    total = projection.core_h_target.sum()
    stages = projection.groupby("stage").core_h_target.sum().sort_values(ascending=False)
    lines = [
        sizes,
        "",
        f"Projected CPU core-hours at {label}: **{total:,.1f}** "
        f"(the run's measured core-seconds per rule, scaled by each rule's work; every job pays the run's cheapest job as start-up).",
        "",
        "| Stage | core-h | share % |",
        "|---|---:|---:|",
    ]
    lines += [f"| {stage} | {h:,.1f} | {100 * h / total:.1f} |" for stage, h in stages.items()]
    lines += [
        "",
        "| Rule | stage | grows with | jobs (run / target) | CPU s in the run | core-h at target |",
        "|---|---|---|---:|---:|---:|",
    ]
    lines += [
        f"| {r.rule} | {r.stage} | {r.unit if isinstance(r.unit, str) else 'fixed'} | {r.jobs_run} / {r.jobs_target} | "
        f"{r.cpu_s_run:,.0f} | {r.core_h_target:,.2f} |"
        for r in projection.itertuples()
    ]
    return "\n".join(lines) + "\n"
