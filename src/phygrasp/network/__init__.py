"""The PhyGrasp bridge network: data, model, losses, training, grasp-pair inference."""

from phygrasp.network.data import BridgeData
from phygrasp.network.inference import predict_pairs
from phygrasp.network.train import train_bridge

__all__ = ["BridgeData", "predict_pairs", "train_bridge"]
