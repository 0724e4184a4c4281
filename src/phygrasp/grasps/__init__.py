"""Analytical grasp labels (paper §III-B): per-object point clouds, ray-shot two-finger candidates,
a soft-finger SOCP force check (least squeeze against every external wrench, fragility at the grip
force), and affordance maps. The model is written down in docs/force-model.md.

    sample_clouds(objects_table, objects_dir, n_points, seed)                -> CLOUDS
    label_instances(instances, objects_table, objects_dir, clouds, gripper, params, seed, progress)
                                                                             -> (GRASPS, REJECTS, summary)
    label_instances_force_aware(...the same...)                              -> (GRASPS, REJECTS, FORCE_GRASPS, summary)
    label_pairs(pairs, instances, objects_table, objects_dir, clouds, gripper, params)
                                                                             -> FORCE_INTERVALS of given pairs
    render_affordance_maps(grasps, clouds, out_dir, ...)                     -> PNG paths
"""

from phygrasp.lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__,
    {
        "render_affordance_maps": "figures",
        "DEFAULT_PARAMS": "labels",
        "label_instances": "labels",
        "label_instances_force_aware": "labels",
        "label_pairs": "pair_labels",
        "sample_clouds": "labels",
    },
)
