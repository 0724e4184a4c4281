"""The ``local`` backend with the bundled SmolLM2-135M-Instruct (two short greedy generations),
and its generation controls."""

import pyarrow as pa
import pytest
from test_language_rules import instance

from phygrasp.language import summarise_instances
from phygrasp.language.backends import complete_cached
from phygrasp.language.cache import ReplyCache
from phygrasp.language.llm import (
    BUNDLED_GGUF,
    LocalChat,
    _ParagraphEnd,
    _ReplyOnly,
    bundled_model_path,
    chat_text,
    first_paragraph,
    load_causal_lm,
)
from phygrasp.language.paragraph import paragraph
from phygrasp.language.prompts import summary_messages
from phygrasp.language.settings import settings
from phygrasp.schemas import INSTANCES, LANGUAGE


def test_bundled_model_is_found_on_disk():
    path = bundled_model_path()
    assert path.name == BUNDLED_GGUF and path.stat().st_size > 50e6


@pytest.mark.slow
def test_the_kept_fp32_copy_loads_the_same_model_as_the_gguf(tmp_path, monkeypatch):
    import numpy as np
    import torch

    from phygrasp.features.language import pooled_hidden_states

    monkeypatch.setenv("PHYGRASP_CACHE_DIR", str(tmp_path))
    texts = ["A porcelain mug with a rubber handle.", "Grasp the wooden handle, not the steel blade. It is sharp."]
    loads = []
    for _ in range(2):  # the first parses the GGUF and keeps a copy, the second loads the copy
        model, tokenizer, name = load_causal_lm(None)
        states = pooled_hidden_states(texts, model, tokenizer, [6, 30], ["mean", "last"], 2)
        loads.append((model, tokenizer, name, states))
    (gguf_model, gguf_tok, gguf_name, gguf_states), (copy_model, copy_tok, copy_name, copy_states) = loads
    (copy_dir,) = (tmp_path / "llm").iterdir()
    assert copy_model.config._name_or_path == str(copy_dir) != gguf_model.config._name_or_path
    assert copy_name == gguf_name == BUNDLED_GGUF  # artefacts name the model, not where it was read
    copy_weights = copy_model.state_dict()
    assert all(torch.equal(w, copy_weights[k]) for k, w in gguf_model.state_dict().items())
    assert copy_tok(texts)["input_ids"] == gguf_tok(texts)["input_ids"]
    assert copy_tok.chat_template == gguf_tok.chat_template and copy_tok.padding_side == gguf_tok.padding_side
    assert all(np.array_equal(copy_states[k], gguf_states[k]) for k in gguf_states)


@pytest.mark.slow
def test_local_backend_generates_summaries_and_reruns_from_cache(tmp_path):
    import torch

    torch.set_num_threads(2)
    rows = [
        instance("mug_1:0", "mug", ["body", "handle"], ["porcelain", "rubber"]),
        instance("knife_2:0", "knife", ["blade", "handle"], ["steel", "wood"], preference=[0.1, 0.9]),
    ]
    cfg = {"summary": {"backend": "local", "max_new_tokens": 24, "unfaithful": "keep"}, "local": {"batch_size": 2}}
    chat = LocalChat(**settings(cfg)["local"])
    messages = [summary_messages(paragraph(r)) for r in rows]
    replies = complete_cached(chat, messages, 24, ReplyCache(tmp_path / "cache"))
    # the GGUF's own ChatML template, not the plain "User: ... Assistant:" fallback
    assert chat_text(chat.tokenizer, messages[0]).endswith("<|im_end|>\n<|im_start|>assistant\n")
    texts = [r.text for r in replies]
    assert all(isinstance(t, str) and len(t.split()) >= 3 and "\n" not in t for t in texts), texts
    # summarise_instances is answered by the cache (the model is never loaded) and checks every reply
    out = summarise_instances(pa.Table.from_pylist(rows, schema=INSTANCES), cfg, 0, tmp_path / "cache")
    assert out.schema == LANGUAGE and out.column("summary").to_pylist() == texts
    assert all(s == "ok" or s.startswith("unfaithful: ") for s in out.column("status").to_pylist())
    assert set(out.column("model").to_pylist()) == {BUNDLED_GGUF}
    assert set(out.column("backend").to_pylist()) == {"local"}


def test_generation_settings_default_to_the_config_and_key_the_cache():
    chat = LocalChat()
    assert {k: getattr(chat, k) for k in settings(None)["local"]} == settings(None)["local"]
    messages = summary_messages("There is a mug.")
    assert chat.request_body(messages, 8) != LocalChat(no_repeat_ngram_size=0).request_body(messages, 8)


def test_loop_controls_act_on_the_reply_only():
    import torch
    from transformers import NoRepeatNGramLogitsProcessor, RepetitionPenaltyLogitsProcessor

    prompt = [5, 6, 7]
    scores = torch.ones(1, 10)
    ban = _ReplyOnly(NoRepeatNGramLogitsProcessor(2), len(prompt))
    assert torch.isfinite(ban(torch.tensor([prompt + [5]]), scores.clone())).all()  # (5, 6) is the prompt's
    assert ban(torch.tensor([prompt + [5, 6, 5]]), scores.clone())[0, 6] == -float("inf")  # the reply's own
    penalty = _ReplyOnly(RepetitionPenaltyLogitsProcessor(2.0), len(prompt))
    out = penalty(torch.tensor([prompt + [8]]), scores.clone())[0]
    assert out[8] == 0.5 and out[5] == out[6] == out[7] == 1.0


def test_the_reply_stops_at_the_end_of_its_paragraph():
    import torch

    class Characters:  # token id = character code
        def batch_decode(self, ids, skip_special_tokens=True):
            return ["".join(map(chr, row.tolist())) for row in ids]

    replies = ["\n abc", "\na\nbc", "ab\ncd"]
    ids = torch.tensor([[ord(c) for c in "P\n" + r] for r in replies])
    assert _ParagraphEnd(Characters(), 2)(ids, None).tolist() == [False, True, True]
    assert [first_paragraph(r) for r in replies] == ["abc", "a", "ab"]
