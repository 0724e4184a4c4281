"""Language features: a causal LM's hidden state at one layer, mean-pooled over the text's tokens.

The paper takes Llama-2-7B's layer-20 hidden state (of 32 layers, 4096-d). Here any Hugging Face
causal LM works (a ``(model, tokenizer)`` pair, e.g. from ``phygrasp.language.llm.load_causal_lm``).

Layer convention (transformers' ``output_hidden_states``): ``hidden_states[0]`` is the embedding
output and ``hidden_states[k]`` the output of decoder block k (1-based), so ``layer=k`` is "after
k of the model's N blocks"; ``layer=N`` is the final hidden state, which for Llama-style models
already has the final RMSNorm applied. The default model, SmolLM2-135M-Instruct (30 blocks,
576-d), uses ``layer = round(20 / 32 * 30) = 19``, the paper's relative depth.

Pooling: mean over the text's own tokens (attention mask = 1), in float32. Texts are tokenised
with right padding: with causal attention, padding after a text cannot change its hidden states
and its positions start at 0, so a text's feature does not depend on the batch it is in (up to
floating-point summation order).
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import torch

from phygrasp.schemas import LANGUAGE_FEATURES, write_table

NEUTRAL_SENTENCE = "This is an object."  # the paper's "w/o language" ablation input (FACTS §3)
POOLING = "mean_nonpad"
PAPER_LAYER, PAPER_DEPTH = 20, 32


def relative_layer(num_layers: int) -> int:
    """The block index at the paper's relative depth (20 of 32) for a model with ``num_layers``."""
    return int(round(PAPER_LAYER / PAPER_DEPTH * num_layers))


def default_layer(model) -> int:
    """``relative_layer`` of the model's block count (19 for SmolLM2-135M's 30 blocks)."""
    return relative_layer(int(model.config.num_hidden_layers))


@torch.no_grad()
def extract_language(texts: list[str], model, tokenizer, layer: int, batch_size: int = 16) -> np.ndarray:
    """(len(texts), hidden_size) float32: hidden state ``layer`` mean-pooled over each text's tokens.
    Batches are formed from length-sorted texts (less padding); output keeps the input order."""
    n_layers = int(model.config.num_hidden_layers)
    if not 0 <= layer <= n_layers:
        raise ValueError(f"layer {layer} outside 0..{n_layers} (0 = embeddings)")
    if tokenizer.pad_token is None:
        tokenizer.pad_token = tokenizer.eos_token
    out = np.empty((len(texts), int(model.config.hidden_size)), np.float32)
    lengths = [len(tokenizer(t, add_special_tokens=True)["input_ids"]) for t in texts]
    order = np.argsort(lengths, kind="stable")
    side, tokenizer.padding_side = tokenizer.padding_side, "right"
    was_training = model.training
    model.eval()
    try:
        for s in range(0, len(texts), max(1, batch_size)):
            rows = order[s : s + batch_size]
            enc = tokenizer([texts[i] for i in rows], return_tensors="pt", padding=True)
            mask = enc["attention_mask"]
            hidden = hidden_state(model, layer, enc["input_ids"], mask)
            m = mask.unsqueeze(-1).to(torch.float32)
            out[rows] = ((hidden.float() * m).sum(1) / m.sum(1).clamp_min(1.0)).numpy()
    finally:
        tokenizer.padding_side = side
        model.train(was_training)
    return out


class _Stop(Exception):
    """Raised by a forward hook to end a forward pass once the wanted block has run."""


def hidden_state(model, layer: int, input_ids: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """``output_hidden_states[layer]`` of the model, computing only blocks 1..layer: the blocks
    after it and the LM head (a vocabulary-sized matmul per token) never run. Models without a
    ``layers`` list on their decoder, the embeddings (0) and the last, normed layer take the
    full forward pass."""
    decoder = model.get_decoder() if hasattr(model, "get_decoder") else None
    blocks = getattr(decoder, "layers", None)
    if blocks is None or not 0 < layer < len(blocks):
        return model(input_ids=input_ids, attention_mask=mask, output_hidden_states=True).hidden_states[layer]
    captured = []

    def keep_and_stop(_module, _args, output):
        captured.append(output[0] if isinstance(output, tuple) else output)
        raise _Stop

    handle = blocks[layer - 1].register_forward_hook(keep_and_stop)
    try:
        decoder(input_ids=input_ids, attention_mask=mask)
    except _Stop:
        pass
    finally:
        handle.remove()
    return captured[0]


def neutral_feature(model, tokenizer, layer: int) -> np.ndarray:
    """(hidden_size,) float32 feature of ``NEUTRAL_SENTENCE`` (the w/o-language ablation)."""
    return extract_language([NEUTRAL_SENTENCE], model, tokenizer, layer, 1)[0]


def language_schema(model_name: str, layer: int, pooling: str = POOLING) -> pa.Schema:
    """LANGUAGE_FEATURES with the model name, layer and pooling in its metadata."""
    meta = dict(LANGUAGE_FEATURES.metadata)
    meta.update({b"phygrasp.model": model_name.encode(), b"phygrasp.layer": str(int(layer)).encode(), b"phygrasp.pooling": pooling.encode()})
    return LANGUAGE_FEATURES.with_metadata(meta)


def write_language_features(path, instance_ids: list[str], features: np.ndarray, model_name: str, layer: int, pooling: str = POOLING) -> None:
    """One LANGUAGE_FEATURES shard: instance_id, feature (list<float32>), metadata as above."""
    feats = np.ascontiguousarray(features, dtype=np.float32)
    column = pa.ListArray.from_arrays(np.arange(0, feats.size + 1, feats.shape[1], dtype=np.int32), pa.array(feats.reshape(-1)))
    table = pa.table({"instance_id": pa.array(instance_ids, pa.string()), "feature": column})
    write_table(table, path, language_schema(model_name, layer, pooling))


def read_language_features(path) -> tuple[list[str], np.ndarray, dict]:
    """instance_ids, features (n, D) float32 and {model, layer, pooling} of a written shard."""
    from phygrasp.schemas import read_table

    table = read_table(path, LANGUAGE_FEATURES)
    meta = table.schema.metadata
    col = table.column("feature").combine_chunks()
    feats = np.asarray(col.flatten(), np.float32).reshape(table.num_rows, -1)
    info = {"model": meta[b"phygrasp.model"].decode(), "layer": int(meta[b"phygrasp.layer"]), "pooling": meta[b"phygrasp.pooling"].decode()}
    return table.column("instance_id").to_pylist(), feats, info


def language_features_from_path(texts: list[str], model_path: str | None = None, layer: int | None = None, batch_size: int = 16) -> tuple[np.ndarray, np.ndarray, dict]:
    """Load a local causal LM (``phygrasp.language.llm.load_causal_lm``: None = bundled SmolLM2),
    then return the texts' features, the neutral sentence's feature and {model, layer, pooling}.
    ``layer`` None = ``default_layer`` (the paper's relative depth)."""
    from phygrasp.language.llm import load_causal_lm

    model, tokenizer, name = load_causal_lm(model_path)
    layer = default_layer(model) if layer is None else int(layer)
    feats = extract_language(texts, model, tokenizer, layer, batch_size)
    return feats, neutral_feature(model, tokenizer, layer), {"model": name, "layer": layer, "pooling": POOLING}
