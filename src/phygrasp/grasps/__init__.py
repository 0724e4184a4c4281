"""Analytical grasp labels (paper §III-B): per-object point clouds, ray-shot two-finger candidates,
a soft-finger SOCP force check (least squeeze against every external wrench, fragility at the grip
force), and affordance maps. The model is written down in docs/force-model.md.

    sample_clouds(objects_table, objects_dir, n_points, seed)                -> CLOUDS
    label_instances(instances, objects_table, objects_dir, clouds, gripper, params, seed, progress)
                                                                             -> (GRASPS, REJECTS, summary)
    render_affordance_maps(grasps, clouds, out_dir, ...)                     -> PNG paths
"""

from phygrasp.grasps.figures import render_affordance_maps
from phygrasp.grasps.labels import DEFAULT_PARAMS, label_instances, sample_clouds

__all__ = ["DEFAULT_PARAMS", "label_instances", "render_affordance_maps", "sample_clouds"]
