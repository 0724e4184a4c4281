"""The PhyGrasp bridge network: data, model, losses, training, grasp-pair inference.

data.BridgeData / data.bridge_inputs(xyz, normals, global, local, language, neutral)  (one query)
train.train_bridge(...)                 a trained model folder
inference.predict_pairs(...)            ranked pairs and affordance maps
"""

from phygrasp.lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__, {"BridgeData": "data", "predict_pairs": "inference", "train_bridge": "train"}
)
