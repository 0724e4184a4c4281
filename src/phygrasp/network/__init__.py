"""The PhyGrasp bridge network: data, model, losses, training, grasp-pair inference, force head.

data.BridgeData / data.bridge_inputs(xyz, normals, global, local, language, neutral)  (one query)
train.train_bridge(...)                 a trained model folder
inference.predict_pairs(...)            ranked pairs and affordance maps
counterfactual.sibling_map / with_language / counterfactual_data
                                        a test instance fed its sibling's text or the neutral one
force_head.load_force_data / train_force_head / predict_forces
                                        a grip force per pair over a frozen bridge network
"""

from phygrasp.lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__, {"BridgeData": "data", "predict_pairs": "inference", "train_bridge": "train"}
)
