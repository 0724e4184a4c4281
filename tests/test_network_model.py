"""Bridge network layers, variants and losses."""

import math

import pytest
import torch

from phygrasp.network.losses import AutomaticWeightedLoss, affordance_loss, embedding_loss, match_loss
from phygrasp.network.model import BridgeNet


def _inputs(b=3, m=5, dl=20, dg=12, dloc=64, seed=0):
    g = torch.Generator().manual_seed(seed)
    return (
        torch.randn(b, dl, generator=g),
        torch.randn(b, dg, generator=g),
        torch.randn(b, m, dloc, generator=g).half(),
        torch.randn(b, m, 3, generator=g),
    )


def test_sizes_follow_the_inputs_and_the_paper():
    net = BridgeNet(20, 12, 64)
    assert net.language_mlp[0].in_features == 20 and net.global_mlp[0].in_features == 12
    assert net.affordance_head[0].in_features == 131  # 64 global code + 64 local + 3 xyz
    assert net.pair_head[0].in_features == 64  # two 32-d embeddings
    aff, emb = net(*_inputs())
    assert aff.shape == (3, 5) and emb.shape == (3, 5, 32)
    assert torch.all((aff >= 0) & (aff <= 1))
    assert BridgeNet(20, 12, 64, "no_local").affordance_head[0].in_features == 67
    assert BridgeNet(20, 12, 64, "no_global").fuse[0].in_features == 128
    with pytest.raises(ValueError):
        BridgeNet(20, 12, 64, "no_vision")


@pytest.mark.parametrize("variant", ["full", "no_local"])
def test_heads_equal_the_layers_on_the_concatenated_point_input(variant):
    torch.manual_seed(0)
    net = BridgeNet(20, 12, 64, variant)
    point = net.point_features(*_inputs(m=7))
    blocks = [point.code[:, None].expand(-1, 7, -1), *([point.local] if net.use_local else []), point.xyz]
    concat = torch.cat(blocks, -1)
    assert concat.shape[-1] == net.affordance_head[0].in_features
    torch.testing.assert_close(net.affordance(point), torch.sigmoid(net.affordance_head(concat).squeeze(-1)))
    torch.testing.assert_close(net.embed(point), net.embedding_head(concat))
    torch.testing.assert_close(net.embed(point.at(slice(2, 5))), net.embedding_head(concat[:, 2:5]))


@pytest.mark.parametrize("variant, ignored", [("no_local", 2), ("no_global", 1), ("full", None)])
def test_ablated_inputs_do_not_reach_the_outputs(variant, ignored):
    torch.manual_seed(0)
    net = BridgeNet(20, 12, 64, variant).eval()
    x = list(_inputs())
    aff, emb = net(*x)
    for k in range(3):
        y = list(x)
        y[k] = y[k] + 1.0
        aff2, emb2 = net(*y)
        same = torch.allclose(aff, aff2) and torch.allclose(emb, emb2)
        assert same == (k == ignored), (variant, k)


def test_standardisation_uses_training_statistics():
    net = BridgeNet(4, 3, 64)
    lang = torch.tensor([[1.0, 2, 3, 4], [3.0, 2, 5, 4]])
    net.fit_inputs(lang, torch.randn(5, 3), torch.randn(5, 7, 64))
    out = net.norm_language(lang)
    assert torch.allclose(out[:, 0], torch.tensor([-1.0, 1.0])) and torch.all(out[:, 1] == 0)  # constant dim -> 0


def test_embedding_loss_hand_computed():
    e_i = torch.zeros(1, 3, 2)
    e_j = torch.tensor([[[1.0, 0.0], [0.0, 1.0], [0.0, 3.0]]])  # distances 1, 1, 3
    label = torch.tensor([[1.0, 0.0, 0.0]])
    weight = torch.tensor([[1.0, 1.0, 0.0]])  # the third pair is padding
    # positive: 2 * (1 - 0.4)^2 = 0.72; negative: (2 - 1)^2 = 1
    assert float(embedding_loss(e_i, e_j, label, weight, 0.4, 2.0, 2.0)) == pytest.approx(1.72)
    weight[0, 2] = 1.0  # negative at distance 3 > delta_n adds 0, halves the negative mean
    assert float(embedding_loss(e_i, e_j, label, weight, 0.4, 2.0, 2.0)) == pytest.approx(0.72 + 0.5)


def test_match_and_affordance_losses():
    logits = torch.tensor([[0.0, 10.0, -10.0, 5.0]])
    label = torch.tensor([[1.0, 1.0, 0.0, 0.0]])
    weight = torch.tensor([[1.0, 1.0, 1.0, 0.0]])
    expected = (math.log(2) + math.log1p(math.exp(-10)) * 2) / 3
    assert float(match_loss(logits, label, weight)) == pytest.approx(expected, rel=1e-5)
    assert float(affordance_loss(torch.tensor([0.5, 1.0]), torch.tensor([0.0, 1.0]))) == pytest.approx(0.125)


def test_automatic_weighted_loss():
    awl = AutomaticWeightedLoss(2)
    total = awl([torch.tensor(2.0), torch.tensor(4.0)])
    assert float(total.detach()) == pytest.approx(0.5 * 2 + 0.5 * 4 + 2 * math.log(2))
    total.backward()
    # d/dsigma (0.5 L / s^2 + log(1 + s^2)) at s = 1: -L + 1
    assert awl.sigma.grad.tolist() == pytest.approx([-1.0, -3.0])
