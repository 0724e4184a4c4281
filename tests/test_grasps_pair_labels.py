"""The interval of a given pair (phygrasp.grasps.pair_labels): a labelled force-aware positive gets
its label's interval back, a labelled negative and a pair whose closing line leaves the box
elsewhere get none, and
label_pairs writes one row per instance's top-1 pair."""

import numpy as np
import pyarrow as pa
from test_grasps_force_aware import PARAMS, boxes  # noqa: F401 (a fixture)

from phygrasp.grasps import label_pairs
from phygrasp.grasps.geometry import PartUnion
from phygrasp.grasps.labels import DEFAULT_PARAMS, cloud_arrays, force_checker, label_instances_force_aware
from phygrasp.grasps.pair_labels import pair_intervals
from phygrasp.gripper import Gripper
from phygrasp.objects import load_parts
from phygrasp.schemas import FORCE_INTERVALS


def test_a_labelled_positive_gets_its_interval_back_and_a_negative_or_a_pair_on_one_face_none(boxes):  # noqa: F811
    instances, objects, root, clouds = boxes
    _, _, force, _ = label_instances_force_aware(*boxes, Gripper(), PARAMS, seed=3)
    union = PartUnion(load_parts(root, objects.to_pylist()[0]))
    cloud = cloud_arrays(clouds)["box"]
    checker = force_checker(Gripper(), {**DEFAULT_PARAMS, **PARAMS})
    insts = {r["instance_id"]: r for r in instances.to_pylist()}
    checked = []  # negatives traced again, per instance
    for row in force.to_pylist():
        p1, p2, n1 = (np.array(row[f"pos_{c}"]) for c in ("p1", "p2", "n1"))
        # the pair's first contact takes its nearest cloud point's normal: keep those on the same face
        same = (
            np.einsum("ij,ij->i", cloud[1][[np.argmin(np.linalg.norm(cloud[0] - p, axis=1)) for p in p1]], n1) > 0.999
        )
        assert same.sum() >= 5
        lo, hi = pair_intervals(union, insts[row["instance_id"]], cloud, p1[same], p2[same], Gripper(), checker, 5e-4)
        np.testing.assert_allclose(lo, np.array(row["pos_squeeze_min"])[same], rtol=1e-4)
        np.testing.assert_allclose(hi, np.array(row["pos_squeeze_max"])[same], rtol=1e-4)
        # a kept negative holds at no squeeze up to max_force: traced again, it gets no interval
        q1, q2, m1 = (np.array(row[f"neg_{c}"]).reshape(-1, 3) for c in ("p1", "p2", "n1"))
        near = cloud[1][[np.argmin(np.linalg.norm(cloud[0] - p, axis=1)) for p in q1]]
        on_face = np.einsum("ij,ij->i", near, m1) > 0.999
        checked.append(int(on_face.sum()))
        lo, _ = pair_intervals(
            union, insts[row["instance_id"]], cloud, q1[on_face], q2[on_face], Gripper(), checker, 5e-4
        )
        assert np.isnan(lo).all()
    assert sum(checked) >= 5
    top = cloud[0][np.argmax(cloud[0][:, 2])]  # two points of the top face: the line never enters the box
    lo, hi = pair_intervals(
        union, insts["box:0"], cloud, top[None], (top + [0.01, 0, 0])[None], Gripper(), checker, 5e-4
    )
    assert np.isnan(lo).all() and np.isnan(hi).all()


def test_label_pairs_labels_each_instances_top_pair(boxes):  # noqa: F811
    instances, objects, root, clouds = boxes
    xyz = cloud_arrays(clouds)["box"][0]
    centre = xyz.mean(0)

    def face_centre(side):  # the cloud point of the face x = min or max nearest the face's middle
        x = xyz[:, 0].min() if side < 0 else xyz[:, 0].max()
        on = np.flatnonzero(np.abs(xyz[:, 0] - x) < 1e-6)
        return on[np.argmin(np.linalg.norm(xyz[on, 1:] - centre[1:], axis=1))]

    left, right = face_centre(-1), face_centre(1)  # across the 6 cm side
    pair = {"p1": xyz[left].tolist(), "p2": xyz[right].tolist(), "n1": [-1.0, 0, 0], "n2": [1.0, 0, 0]}
    pairs = pa.Table.from_pylist(
        [{"instance_id": f"box:{k}", "rank": r, **pair, "score": 0.0} for k in range(3) for r in (0, 1)]
    )
    out = label_pairs(pairs, instances, objects, root, clouds, Gripper(), PARAMS)
    assert out.schema.equals(FORCE_INTERVALS) and out.column("instance_id").to_pylist() == ["box:0", "box:1", "box:2"]
    assert out.column("i").to_pylist() == [left] * 3 and out.column("j").to_pylist() == [right] * 3
    lo, hi = (np.array(out.column(c).to_pylist()) for c in ("s_min", "end"))
    assert lo[0] < 20 <= hi[0] and lo[1] > 20 and hi[2] < 20  # ordinary, heavy, fragile
