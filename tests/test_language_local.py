"""The ``local`` backend with the bundled SmolLM2-135M-Instruct (two short greedy generations)."""

import pyarrow as pa
import pytest

from phygrasp.language import summarise_instances
from phygrasp.language.backends import complete_cached
from phygrasp.language.cache import ReplyCache
from phygrasp.language.llm import BUNDLED_GGUF, LocalChat, bundled_model_path
from phygrasp.language.prompts import summary_messages
from phygrasp.schemas import INSTANCES, LANGUAGE
from test_language_rules import instance


def test_bundled_model_is_found_on_disk():
    path = bundled_model_path()
    assert path.name == BUNDLED_GGUF and path.stat().st_size > 50e6


@pytest.mark.slow
def test_local_backend_generates_summaries_and_reruns_from_cache(tmp_path):
    import torch

    torch.set_num_threads(2)
    rows = [instance("mug_1:0", "mug", ["body", "handle"], ["porcelain", "rubber"]),
            instance("knife_2:0", "knife", ["blade", "handle"], ["steel", "wood"], preference=[0.1, 0.9])]
    table = pa.Table.from_pylist(rows, schema=INSTANCES)
    cfg = {"summary": {"backend": "local", "max_new_tokens": 24}, "local": {"batch_size": 2}}
    out = summarise_instances(table, cfg, 0, tmp_path / "cache")
    assert out.schema == LANGUAGE
    assert out.column("status").to_pylist() == ["ok", "ok"]
    summaries = out.column("summary").to_pylist()
    assert all(isinstance(s, str) and len(s.split()) >= 3 for s in summaries), summaries
    assert set(out.column("model").to_pylist()) == {BUNDLED_GGUF}
    assert set(out.column("backend").to_pylist()) == {"local"}
    # the rerun is answered by the cache: the model is never loaded
    chat = LocalChat(None, batch_size=2)
    replies = complete_cached(chat, [summary_messages(p) for p in out.column("paragraph").to_pylist()], 24,
                              ReplyCache(tmp_path / "cache"))
    assert [r.text for r in replies] == summaries and chat.lm is None
