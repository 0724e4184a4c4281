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
def tiny_lm_folder(tmp_path_factory):
    from tokenizers import Tokenizer, models, pre_tokenizers, processors
    from transformers import LlamaConfig, LlamaForCausalLM, PreTrainedTokenizerFast

    folder = tmp_path_factory.mktemp("tiny-llama")
    words = sorted({w for t in TEXTS for w in t.replace(".", " .").split()})
    vocab = {w: i for i, w in enumerate(["[PAD]", "[UNK]", "<s>", "</s>", *words])}
    tok = Tokenizer(models.WordLevel(vocab, unk_token="[UNK]"))
    tok.pre_tokenizer = pre_tokenizers.Sequence([pre_tokenizers.WhitespaceSplit(), pre_tokenizers.Punctuation()])
    tok.post_processor = processors.TemplateProcessing(single="<s> $A", special_tokens=[("<s>", 2)])
    PreTrainedTokenizerFast(
        tokenizer_object=tok, pad_token="[PAD]", unk_token="[UNK]", bos_token="<s>", eos_token="</s>"
    ).save_pretrained(folder)
    torch.manual_seed(0)
    cfg = LlamaConfig(
        vocab_size=len(vocab),
        hidden_size=32,
        intermediate_size=64,
        num_hidden_layers=4,
        num_attention_heads=4,
        num_key_value_heads=2,
        pad_token_id=0,
        bos_token_id=2,
        eos_token_id=3,
    )
    LlamaForCausalLM(cfg).save_pretrained(folder)
    return folder


@pytest.fixture(scope="module")
def tiny_lm(tiny_lm_folder):
    from transformers import AutoModelForCausalLM, AutoTokenizer

    folder = tiny_lm_folder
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


def test_at_batch_size_one_a_texts_feature_is_the_same_bits_whatever_texts_are_beside_it(tiny_lm):
    """batch_size 1: no padding and no batch-mates, so a shard's features do not depend on which
    other texts the shard holds (any ``shards``); larger batches agree only to float tolerance."""
    model, tok = tiny_lm
    every = language.extract_language(TEXTS, model, tok, 2, 1)
    some = [3, 0, 4]
    np.testing.assert_array_equal(language.extract_language([TEXTS[i] for i in some], model, tok, 2, 1), every[some])


def test_neutral_sentence_and_relative_layer(tiny_lm):
    model, tok = tiny_lm
    assert language.NEUTRAL_SENTENCE == "This is an object."
    np.testing.assert_allclose(
        language.neutral_feature(model, tok, 2), _by_hand(model, tok, "This is an object.", 2), atol=1e-5
    )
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
    handles = [
        model.get_decoder().layers[2].register_forward_hook(lambda *a: calls.append("block 3")),
        model.get_output_embeddings().register_forward_hook(lambda *a: calls.append("lm head")),
    ]
    try:
        language.extract_language(TEXTS, model, tok, layer=2, batch_size=3)
        assert calls == []
        language.extract_language(TEXTS[:1], model, tok, layer=4, batch_size=3)  # the last layer: full pass
        assert "block 3" in calls
    finally:
        for h in handles:
            h.remove()


def test_sweep_is_extract_language_per_layer_and_last_pools_the_last_real_token(tiny_lm):
    model, tok = tiny_lm
    sweep = language.pooled_hidden_states(TEXTS, model, tok, [1, 2, 4], ["mean", "last"], batch_size=3)
    assert set(sweep) == {(k, p) for k in (1, 2, 4) for p in ("mean", "last")}
    for k in (1, 2, 4):
        for pooling in ("mean", "last"):  # one pass for all layers = one stopped pass per layer, bit for bit
            np.testing.assert_array_equal(
                sweep[k, pooling], language.extract_language(TEXTS, model, tok, k, 3, pooling)
            )
        for i, text in enumerate(TEXTS):  # batches of 3 pad the shorter texts on the right
            ids = tok(text, return_tensors="pt")["input_ids"]
            with torch.no_grad():
                alone = model(input_ids=ids, output_hidden_states=True).hidden_states[k][0, -1].numpy()
            np.testing.assert_allclose(sweep[k, "last"][i], alone, atol=1e-5)
    assert np.abs(sweep[2, "last"] - sweep[2, "mean"]).max() > 1e-3
    with pytest.raises(ValueError, match="poolings"):
        language.extract_language(TEXTS, model, tok, 2, 3, "max")


def test_one_pass_feature_sets_are_each_feature_alone_bit_for_bit(tiny_lm_folder):
    wanted = [(None, "mean"), language.parse_choice("1-last"), language.parse_choice("3-mean")]
    sets = language.feature_sets_from_path(TEXTS, str(tiny_lm_folder), wanted, batch_size=2)
    assert [info["layer"] for _, info in sets] == [language.relative_layer(4), 1, 3]
    for (feats, info), (layer, pooling) in zip(sets, wanted, strict=True):
        alone, _, alone_info = language.language_features_from_path(TEXTS, str(tiny_lm_folder), layer, 2, pooling)
        np.testing.assert_array_equal(feats, alone)
        assert info == alone_info
    assert not np.array_equal(sets[1][0], sets[2][0])


def test_pooling_is_recorded_in_the_metadata(tiny_lm, tmp_path):
    model, tok = tiny_lm
    path = tmp_path / "lang-last.parquet"
    language.write_language_features(
        path,
        ["a:0"],
        language.extract_language(TEXTS[:1], model, tok, 2, 1, "last"),
        "tiny-llama",
        2,
        language.POOLINGS["last"],
    )
    assert language.read_language_features(path)[2]["pooling"] == "last_nonpad"


@pytest.mark.slow
def test_bundled_model_sweep_holds_the_pipeline_feature_exactly():
    from phygrasp.language.llm import load_causal_lm

    model, tok, _ = load_causal_lm(None)
    texts = TEXTS[:4]
    sweep = language.pooled_hidden_states(texts, model, tok, [4, 19, 30], ["mean", "last"], batch_size=4)
    np.testing.assert_array_equal(
        sweep[19, "mean"], language.extract_language(texts, model, tok, language.default_layer(model), 4)
    )
    for i, text in enumerate(texts):
        with torch.no_grad():
            states = model(
                input_ids=tok(text, return_tensors="pt")["input_ids"], output_hidden_states=True
            ).hidden_states
        for k in (4, 19, 30):
            np.testing.assert_allclose(sweep[k, "last"][i], states[k][0, -1].numpy(), rtol=1e-4, atol=1e-4)
