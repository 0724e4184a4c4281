"""Entry point: paragraphs and summaries for a shard of instances (one LANGUAGE row each)."""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path

import pyarrow as pa

from phygrasp.language import rules
from phygrasp.language.backends import complete_cached, make_backend
from phygrasp.language.cache import ReplyCache
from phygrasp.language.paragraph import paragraph
from phygrasp.language.prompts import prompt_hash, summary_messages
from phygrasp.language.settings import settings
from phygrasp.rng import rng_for
from phygrasp.schemas import LANGUAGE

log = logging.getLogger(__name__)
RULES_MODEL = "rules/1"  # bump when the rules' output changes


def summarise_instances(instances: pa.Table, cfg: dict, seed: int, cache_dir: Path | None,
                        progress: Callable[[int, int], None] | None = None) -> pa.Table:
    """LANGUAGE rows for ``instances`` (INSTANCES rows) with the ``summary.backend`` of ``cfg``.

    ``rules`` draws its wording from ``rng_for(seed, "language", "summary", instance_id)``;
    ``local`` / ``openai`` send :func:`prompts.summary_messages` through the reply cache under
    ``cache_dir`` (None: no cache). A failed instance keeps its paragraph, a null summary and a
    ``failed: ...`` status; the others are unaffected. ``progress(done, total)`` is optional.
    """
    s = settings(cfg)
    kind = s["summary"]["backend"]
    rows = instances.to_pylist()
    paragraphs = [paragraph(r) for r in rows]
    messages = [summary_messages(p) for p in paragraphs]
    if kind == "rules":
        params = s["summary"]["rules"]
        summaries, statuses, model = [], [], RULES_MODEL
        for done, row in enumerate(rows, 1):
            summaries.append(rules.summarise(row, rng_for(seed, "language", "summary", row["instance_id"]), params))
            statuses.append("ok")
            if progress:
                progress(done, len(rows))
    else:
        backend = make_backend(kind, s)
        replies = complete_cached(backend, messages, s["summary"]["max_new_tokens"], ReplyCache(cache_dir), progress)
        summaries = [r.text for r in replies]
        statuses = [r.status for r in replies]
        model = backend.model
        failed = sum(st != "ok" for st in statuses)
        if failed:
            log.warning("%d of %d summaries failed (%s)", failed, len(rows), kind)
    return pa.table({
        "instance_id": [r["instance_id"] for r in rows],
        "paragraph": paragraphs,
        "summary": summaries,
        "backend": [kind] * len(rows),
        "model": [model] * len(rows),
        "prompt_hash": [prompt_hash(m) for m in messages],
        "status": statuses,
    }, schema=LANGUAGE)
