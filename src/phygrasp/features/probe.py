"""Linear probes: do frozen features carry the information the bridge network needs?"""

from __future__ import annotations

import numpy as np

from phygrasp.rng import rng_for


def linear_probe(features: np.ndarray, labels, split, max_iter: int = 2000, held_out: str = "test") -> dict:
    """Standardised multinomial logistic regression fitted on rows with split == "train", scored
    on split == ``held_out``. Returns accuracy, chance (the held-out frequency of the most frequent
    train label), macro-averaged per-class recall and the row counts (n_test: the held-out rows)."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    x = np.asarray(features, np.float32)
    y, split = np.asarray(labels), np.asarray(split)
    tr, te = split == "train", split == held_out
    if tr.sum() == 0 or te.sum() == 0 or len(np.unique(y[tr])) < 2:
        raise ValueError(f"linear_probe needs train and {held_out} rows and at least two train classes")
    clf = make_pipeline(StandardScaler(), LogisticRegression(max_iter=max_iter))
    clf.fit(x[tr], y[tr])
    pred = clf.predict(x[te])
    values, counts = np.unique(y[tr], return_counts=True)
    classes = np.unique(y[te])
    return {
        "accuracy": float(np.mean(pred == y[te])),
        "chance": float(np.mean(y[te] == values[np.argmax(counts)])),
        "balanced_accuracy": float(np.mean([np.mean(pred[y[te] == c] == c) for c in classes])),
        "n_train": int(tr.sum()),
        "n_test": int(te.sum()),
        "n_classes": int(len(np.unique(y))),
    }


def sample_points(
    local: np.ndarray, point_labels: np.ndarray, object_split, per_object: int, seed: int, object_ids
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flatten per-point features (n, P, D) into a probe set: ``per_object`` random points of each
    object (keyed on its id), their labels and their object's split."""
    xs, ys, ss = [], [], []
    for k, oid in enumerate(object_ids):
        sel = rng_for(seed, "probe_points", oid).choice(local.shape[1], min(per_object, local.shape[1]), replace=False)
        xs.append(local[k, sel].astype(np.float32))
        ys.append(point_labels[k, sel])
        ss.append(np.full(len(sel), np.asarray(object_split)[k], dtype=object))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(ss)


def probe_features(vision_shards, clouds, objects, points_per_object: int, seed: int) -> dict:
    """The two linear probes of the features stage on pipeline artefacts: object category from the
    global features, and the (category, part) label of cloud points from the local features, each
    trained on the ``train`` objects and scored on the ``test`` objects of ``objects['split']``.

    vision_shards: ``read_vision_features`` outputs; clouds: a CLOUDS table; objects: object_id,
    category, part_names, split."""
    from phygrasp.features.vision import clouds_arrays, part_vocabulary, point_labels

    ids = [i for shard in vision_shards for i in shard[0]]
    global_feat = np.concatenate([shard[1] for shard in vision_shards])
    local_feat = np.concatenate([shard[2] for shard in vision_shards])
    labels = objects.set_index("object_id").loc[ids].reset_index()
    cloud_ids, _, _, part = clouds_arrays(clouds)
    part = part[[cloud_ids.index(i) for i in ids]]
    y_point = point_labels(labels, ids, part, part_vocabulary(labels))
    x, y, s = sample_points(local_feat, y_point, labels["split"].to_numpy(), points_per_object, seed, ids)
    return {
        "category_from_global": linear_probe(global_feat, labels["category"].to_numpy(), labels["split"].to_numpy()),
        "part_from_local": linear_probe(x, y, s),
    }
