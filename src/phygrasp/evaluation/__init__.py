"""Evaluation: every method's ranked contact pairs (the baselines' from ``phygrasp.baselines``),
their simulated trials and tables.

methods.from_predictions(predictions)                              -> RANKED_PAIRS
methods.evaluate(pairs, method, instances, objects, objects_dir, gripper, sim_cfg, cache_dir, top_k,
                 stop_after_success=...)
                                                                   -> SIM_TRIALS
methods.read_method_trials(paths, methods)                         -> {method: SIM_TRIALS}
tables.table_rows(methods)                                         -> (Table I rows, Table III rows)
tables.challenge_table(trials, twins, methods, top_k, evaluated_on) -> Table IV-sim rows
tables.write_tables(trials, sets, out_dir, ...)                    -> (csv / md / tex paths, metrics)
steering.steering_rows(trials, pairs, maps, truth, splits, instances, clouds, seed, top_k)
                                                                   -> the counterfactual language table
steering.write_steering(rows, out_stem)                            -> [csv, md]
grasp_figure.render_grasps_on_map(clouds, object_id, maps, grasps, title, out_path)
                                                                   -> one instance's top-1 grasps, PNG
challenge_figure.render_twin_pairs(clouds, rows, out_path, title)  -> one twin pair per pattern, PNG
force_table.force_test_set / force_methods / force_table             -> Table V's set, its rows without a network
force_learned.learned_force_pairs(bridge_dir, head_dir, data, test_ids, shared, shared_index, inference,
                                  gripper, variant)              -> {learned Table V row: FORCED_PAIRS}
rulegraph.plot_rulegraph(names, edges, path)                       -> the workflow's rule graph, PNG
evaluation_ids(splits, max_objects, seed) / object_subset(objects, max_objects, seed) / simulated_object_ids(splits)
"""


def object_subset(objects, max_objects: int | None, seed: int) -> set[str]:
    """``max_objects`` of ``objects`` (ids; all of them for None), drawn in one seeded order of the
    sorted ids, so that over the same objects a smaller cap's subset lies inside a larger's."""
    from phygrasp.rng import rng_for

    objects = sorted(set(objects))
    if max_objects is None or max_objects >= len(objects):
        return set(objects)
    return {objects[i] for i in rng_for(seed, "eval", "subset").permutation(len(objects))[:max_objects]}


def evaluation_ids(splits, max_objects: int | None, seed: int) -> list[str]:
    """Test instance ids to evaluate a method on: all of them, or (``max_objects``) those of a
    seeded subset of the test objects (``object_subset``), for sets too costly to run on them all."""
    rows = [r for r in splits.select(["instance_id", "object_id", "split"]).to_pylist() if r["split"] == "test"]
    chosen = object_subset([r["object_id"] for r in rows], max_objects, seed)
    return sorted(r["instance_id"] for r in rows if r["object_id"] in chosen)


def simulated_object_ids(splits) -> set[str]:
    """The objects any simulated trial can touch: those with a test instance (every method ranks
    test instances) or a validation one (the analyses that drive a choice simulate on it), so
    only their parts need a convex decomposition."""
    rows = splits.select(["object_id", "split"]).to_pylist()
    return {r["object_id"] for r in rows if r["split"] in ("test", "val")}
