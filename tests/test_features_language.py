"""Hidden-state language features on a tiny random Llama saved to (and loaded from) a tmp dir."""

import numpy as np
import pytest
import torch

from phygrasp.features import language

TEXTS = [
    "a steel hammer with a wooden handle",
    "glass bottle",
    "This is an object.",
    "the rubber cap of a plastic bottle is the best part to grasp",
    "a very heavy lamp",
]


@pytest.fixture(scope="module")
def tiny_lm(tmp_path_factory):
    from tokenizers import Tokenizer, models, pre_tokenizers, processors
    from transformers import AutoModelForCausalLM, AutoTokenizer, LlamaConfig, LlamaForCausalLM, PreTrainedTokenizerFast

    folder = tmp_path_factory.mktemp("tiny-llama")
    words = sorted({w for t in TEXTS for w in t.replace(".", " .").split()})
    vocab = {w: i for i, w in enumerate(["[PAD]", "[UNK]", "<s>", "</s>", *words])}
    tok = Tokenizer(models.WordLevel(vocab, unk_token="[UNK]"))
    tok.pre_tokenizer = pre_tokenizers.Sequence([pre_tokenizers.WhitespaceSplit(), pre_tokenizers.Punctuation()])
    tok.post_processor = processors.TemplateProcessing(single="<s> $A", special_tokens=[("<s>", 2)])
    PreTrainedTokenizerFast(tokenizer_object=tok, pad_token="[PAD]", unk_token="[UNK]", bos_token="<s>", eos_token="</s>").save_pretrained(folder)
    torch.manual_seed(0)
    cfg = LlamaConfig(vocab_size=len(vocab), hidden_size=32, intermediate_size=64, num_hidden_layers=4, num_attention_heads=4, num_key_value_heads=2, pad_token_id=0, bos_token_id=2, eos_token_id=3)
    LlamaForCausalLM(cfg).save_pretrained(folder)
    model = AutoModelForCausalLM.from_pretrained(folder, local_files_only=True).eval()
    tokenizer = AutoTokenizer.from_pretrained(folder, local_files_only=True)
    tokenizer.padding_side = "left"  # as phygrasp.language.llm sets it for generation
    return model, tokenizer


def _by_hand(model, tokenizer, text, k):
    ids = tokenizer(text, return_tensors="pt")["input_ids"]
    with torch.no_grad():
        hs = model(input_ids=ids, output_hidden_states=True).hidden_states
    assert len(hs) == model.config.num_hidden_layers + 1  # [0] = embeddings
    return hs[k][0].mean(0).numpy()


@pytest.mark.parametrize("layer", [0, 2, 4])
def test_layer_k_equals_output_hidden_states_k_pooled_by_hand(tiny_lm, layer):
    model, tok = tiny_lm
    feats = language.extract_language(TEXTS, model, tok, layer=layer, batch_size=3)
    assert feats.shape == (len(TEXTS), 32) and feats.dtype == np.float32
    for i, text in enumerate(TEXTS):
        np.testing.assert_allclose(feats[i], _by_hand(model, tok, text, layer), atol=1e-5)


def test_layers_differ_and_padding_side_is_restored(tiny_lm):
    model, tok = tiny_lm
    a = language.extract_language(TEXTS, model, tok, layer=1, batch_size=8)
    b = language.extract_language(TEXTS, model, tok, layer=3, batch_size=8)
    assert np.abs(a - b).max() > 1e-3
    assert tok.padding_side == "left"


def test_batch_and_padding_invariance(tiny_lm):
    model, tok = tiny_lm
    alone = np.stack([language.extract_language([t], model, tok, 2, 1)[0] for t in TEXTS])
    for bs in (2, 5):
        np.testing.assert_allclose(language.extract_language(TEXTS, model, tok, 2, bs), alone, atol=1e-5)
    # the short text padded next to the longest one
    pair = language.extract_language([TEXTS[1], TEXTS[3]], model, tok, 2, 2)
    np.testing.assert_allclose(pair, alone[[1, 3]], atol=1e-5)
    assert np.abs(alone[1] - alone[3]).max() > 1e-3


def test_neutral_sentence_and_relative_layer(tiny_lm):
    model, tok = tiny_lm
    assert language.NEUTRAL_SENTENCE == "This is an object."
    np.testing.assert_allclose(language.neutral_feature(model, tok, 2), _by_hand(model, tok, "This is an object.", 2), atol=1e-5)
    assert language.relative_layer(30) == 19 and language.relative_layer(32) == 20
    assert language.default_layer(model) == round(20 / 32 * 4)
    with pytest.raises(ValueError):
        language.extract_language(TEXTS, model, tok, layer=5, batch_size=2)


def test_parquet_round_trip_with_metadata(tiny_lm, tmp_path):
    model, tok = tiny_lm
    feats = language.extract_language(TEXTS, model, tok, 2, 4)
    ids = [f"obj-{i}:0" for i in range(len(TEXTS))]
    path = tmp_path / "lang-000.parquet"
    language.write_language_features(path, ids, feats, "tiny-llama", 2)
    got_ids, got, info = language.read_language_features(path)
    assert got_ids == ids
    np.testing.assert_array_equal(got, feats)
    assert info == {"model": "tiny-llama", "layer": 2, "pooling": "mean_nonpad"}


def test_blocks_after_the_layer_and_the_lm_head_never_run(tiny_lm):
    model, tok = tiny_lm
    calls = []
    handles = [model.get_decoder().layers[2].register_forward_hook(lambda *a: calls.append("block 3")),
               model.get_output_embeddings().register_forward_hook(lambda *a: calls.append("lm head"))]
    try:
        language.extract_language(TEXTS, model, tok, layer=2, batch_size=3)
        assert calls == []
        language.extract_language(TEXTS[:1], model, tok, layer=4, batch_size=3)  # the last layer: full pass
        assert "block 3" in calls
    finally:
        for h in handles:
            h.remove()
