"""Linear probes: do frozen features carry the information the bridge network needs?"""

from __future__ import annotations

import numpy as np

from phygrasp.rng import rng_for


def linear_probe(features: np.ndarray, labels, split, max_iter: int = 2000) -> dict:
    """Standardised multinomial logistic regression fitted on rows with split == "train", scored
    on split == "test". Returns accuracy, chance (the test frequency of the most frequent train
    label), macro-averaged per-class recall and the row counts."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    x = np.asarray(features, np.float32)
    y, split = np.asarray(labels), np.asarray(split)
    tr, te = split == "train", split == "test"
    if tr.sum() == 0 or te.sum() == 0 or len(np.unique(y[tr])) < 2:
        raise ValueError("linear_probe needs train and test rows and at least two train classes")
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


def sample_points(local: np.ndarray, point_labels: np.ndarray, object_split, per_object: int, seed: int, object_ids) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flatten per-point features (n, P, D) into a probe set: ``per_object`` random points of each
    object (keyed on its id), their labels and their object's split."""
    xs, ys, ss = [], [], []
    for k, oid in enumerate(object_ids):
        sel = rng_for(seed, "probe_points", oid).choice(local.shape[1], min(per_object, local.shape[1]), replace=False)
        xs.append(local[k, sel].astype(np.float32))
        ys.append(point_labels[k, sel])
        ss.append(np.full(len(sel), np.asarray(object_split)[k], dtype=object))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(ss)
