"""The baselines PhyGrasp is compared with, each as ranked contact pairs (``ranked.RANKED_PAIRS``
builders):

    analytical.analytical(grasps, seed)                                  -> RANKED_PAIRS (upper bound)
    analytical.physics_blind(instances, objects, objects_dir, clouds, gripper, label_params, seed)
                                                                         -> (RANKED_PAIRS, REJECTS, maps)
    check_controls.check_random(instance_ids, instance_object, clouds, inference_cfg, gripper, seed)
    check_controls.check_centroid(instance_ids, instance_object, clouds, inference_cfg, gripper, seed)
                                                                         -> RANKED_PAIRS (no learning)
    contact_graspnet.rank_instances(instances, objects, objects_dir, gripper, seed, cfg)
                                                                         -> (RANKED_PAIRS, per-object counts)
    vgn: tsdf.build_object_tsdfs, train.train_vgn, predict.predict_vgn   -> TSDFs, a model, RANKED_PAIRS

The check controls are PhyGrasp's inference without the network: its partner rules and cloud-only
pair check, with a random pair, or the pair whose midpoint is nearest the cloud's centroid.
Contact-GraspNet and VGN see a depth camera (``phygrasp.simulation.camera``).
"""
