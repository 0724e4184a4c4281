"""Evaluation: methods as ranked contact pairs, their simulated trials, scenarios and tables.

    methods.analytical(grasps, seed)                                   -> RANKED_PAIRS
    methods.physics_blind(instances, objects, objects_dir, clouds, gripper, label_params, seed)
                                                                       -> (RANKED_PAIRS, REJECTS)
    methods.contact_graspnet(instances, objects, objects_dir, gripper, seed, cfg)
                                                                       -> (RANKED_PAIRS, per-object counts)
    methods.from_predictions(predictions)                              -> RANKED_PAIRS
    methods.evaluate(pairs, method, instances, objects, objects_dir, gripper, sim_cfg, cache_dir, top_k)
                                                                       -> SIM_TRIALS
    scenarios.scenario_objects(root, seed, n_variants) / scenario_instances(objects)
                                                                       -> (INSTANCES, texts)
    tables.write_tables(trials, sets, out_dir, ...)                    -> csv / md / tex paths
"""
