"""Language stage: paragraphs, summaries, the train/val/test split and the hard set (paper §III-C).

Entry points (called by the workflow's scripts):

    summarise_instances(instances, cfg, seed, cache_dir, progress=None) -> LANGUAGE table
    split_instances(instances, cfg, seed)                               -> SPLITS table (no judge yet)
    judge_hard_set(splits, language, instances, cfg, seed, cache_dir)   -> SPLITS table, hard set marked

``cfg`` is the ``language`` config section (keys and defaults: ``settings.DEFAULTS``).
``llm.load_causal_lm(model_path)`` is the one loader of local causal LMs (the bundled SmolLM2 by
default). Modules: paragraph (input text), prompts (every prompt), rules (offline summaries),
backends / llm / openai_client (LLMs) and reply (what they return), cache (reply cache), splits, judge.
"""

from phygrasp.lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(
    __name__, {"judge_hard_set": "judge", "split_instances": "splits", "summarise_instances": "summary"}
)
