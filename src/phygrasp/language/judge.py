"""Entry point: judge the test set and mark the hard set (paper Listing 3).

Backends (``hard_set.backend``):

- ``rules`` (offline, default): :func:`hard_scores` over the five cues, computed from each
  instance's physics (not from its text); the hard set is the top ``round(fraction * n_test)``
  test instances by score, ties broken by ``rng_for(seed, "language", "judge", instance_id)``.
  ``judge_answer`` is "A" for the hard set and "B" for the rest; ``judge_score`` holds the score.
- ``local`` / ``openai``: the paper's A / B / "I don't know" prompt on each test instance's summary
  (its paragraph when there is none), parsed strictly by :func:`parse_judge_reply`; an
  unparseable reply gets one follow-up asking for exactly one answer. The hard set is the "A"s.

:func:`judge_report` measures a judged test set: the share of each answer, whether the
distribution is degenerate (one answer for nearly every instance: the hard set is then no
selection) and, for an LLM judge, its agreement with the rules judge on the same instances.
"""

from __future__ import annotations

import logging
import re
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from phygrasp.language.backends import complete_cached, make_backend
from phygrasp.language.cache import ReplyCache
from phygrasp.language.paragraph import paragraph
from phygrasp.language.prompts import judge_messages, judge_retry_messages
from phygrasp.language.settings import settings
from phygrasp.rng import rng_for
from phygrasp.schemas import SPLITS

log = logging.getLogger(__name__)

ANSWERS = ("A", "B", "unknown", "unparseable", "failed")
DEGENERATE_SHARE = 0.9  # a judge giving one answer to this share of the test set does not select
FRICTION_RANGE = (0.30, 0.80)  # the material table's friction range
DENSITY_RANGE = (600.0, 21450.0)  # kg/m^3, the material table's density range (log scale)

_WRAP = " \t\r\n\"'`*_()[]{}<>"
_UNKNOWN = re.compile(r"(i\s+)?(do\s*n[o']?t|do\s+not)\s+know|not\s+sure|unsure|i'?m\s+not\s+sure", re.I)
_PREFIX = re.compile(r"((the|my)\s+)?(final\s+)?(answer|category)(\s+is)?\s*[:=\-]?\s*", re.I)
_LABEL = re.compile(r"([ab])(?![a-z0-9'])(.*)", re.I | re.S)
_BREAK = re.compile(r"\s*([.,;:!?)\]\-\u2013\u2014]|\n)")


def parse_judge_reply(reply: str | None) -> str:
    """Map a judge reply to "A", "B", "unknown" or "unparseable", strictly.

    ========================================  ==============  ===========================================
    reply                                     parsed          why
    ========================================  ==============  ===========================================
    ``A``, ``a``, ``A.``, ``a.``, ``(B)``     A / B           a lone label, any case, wrapped or punctuated
    ``Answer: B``, ``Category A``,            B / A           an answer/category prefix, then the label
    ``The answer is B.``
    ``A. It is made of gold.``                A               label, a break (. , ; : ! ? ) - newline),
                                                              an explanation that names no other label
    ``I don't know``, ``I do not know.``,     unknown         the paper's third option, whole reply only
    ``Not sure``
    ``Category A or B?``, ``A or B``,         unparseable     no break after the label, or the
    ``A. But maybe B``, ``A because ...``                     explanation names the other label (capital)
    ``Apple``, ``Answer: C``, empty           unparseable     no label at all
    ========================================  ==============  ===========================================

    Unlike the authors' check (any capital "A" anywhere counted as A), "Category A or B?" is not A.
    """
    text = (reply or "").strip(_WRAP + ".!")
    if _UNKNOWN.fullmatch(text):
        return "unknown"
    prefix = _PREFIX.match(text)
    if prefix and prefix.end() > 0:
        text = text[prefix.end() :].strip(_WRAP)
    label = _LABEL.fullmatch(text)
    if not label:
        return "unparseable"
    answer, rest = label.group(1).upper(), label.group(2)
    if rest.strip(_WRAP + ".!"):
        other = "B" if answer == "A" else "A"
        if not _BREAK.match(rest) or re.search(rf"(?<![A-Za-z]){other}(?![A-Za-z])", rest):
            return "unparseable"
    return answer


def _ragged(table: pa.Table, column: str) -> tuple[np.ndarray, np.ndarray]:
    """A list column as (flat values, start offset of each row) for ``np.ufunc.reduceat``."""
    col = table.column(column)
    counts = pc.list_value_length(col).to_numpy(zero_copy_only=False)
    flat = pc.list_flatten(col).to_numpy(zero_copy_only=False)
    return flat, np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)


def hard_scores(instances: pa.Table, common_materials: set[str]) -> np.ndarray:
    """The rules judge's score in [0, 1] per instance: the mean of five cues, each in [0, 1].

    1. uncommon material: share of parts whose material is not in ``common_materials``;
    2. higher friction: mean part friction, linear over :data:`FRICTION_RANGE`;
    3. heavier: bulk density (mass / total volume), log-linear over :data:`DENSITY_RANGE`;
    4. fragile: (5 - the most fragile part's level) / 4;
    5. specific guidance: 1 - entropy / log(n_parts) of the grasp probabilities (0 without them).
    """
    if instances.num_rows == 0:
        return np.zeros(0)
    material, starts = _ragged(instances, "part_material")
    n = np.diff(np.append(starts, material.size))
    friction = _ragged(instances, "part_friction")[0]
    density = _ragged(instances, "part_density")[0]
    mass = _ragged(instances, "part_mass")[0]
    fragility = _ragged(instances, "part_fragility")[0]
    pref = _ragged(instances, "part_preference")[0]
    uncommon = np.add.reduceat(~np.isin(material, list(common_materials)), starts) / n
    mean_friction = np.add.reduceat(friction, starts) / n
    bulk = np.add.reduceat(mass, starts) / np.add.reduceat(mass / density, starts)
    p = pref / np.repeat(np.add.reduceat(pref, starts), n)
    entropy = -np.add.reduceat(np.where(p > 0, p * np.log(np.where(p > 0, p, 1.0)), 0.0), starts)
    specific = np.array(instances.column("has_preference").to_pylist()) & (n > 1)
    cues = np.column_stack(
        [
            uncommon,
            (mean_friction - FRICTION_RANGE[0]) / (FRICTION_RANGE[1] - FRICTION_RANGE[0]),
            np.log(bulk / DENSITY_RANGE[0]) / np.log(DENSITY_RANGE[1] / DENSITY_RANGE[0]),
            (5 - np.minimum.reduceat(fragility, starts)) / 4,
            np.where(specific, 1 - entropy / np.log(np.maximum(n, 2)), 0.0),
        ]
    )
    return np.clip(cues, 0, 1).mean(axis=1)


def _rules_judge(test_rows: pa.Table, test_ids: list[str], cfg: dict, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(hard flags, scores) of the rules judge: the top ``fraction`` of the test set by score."""
    scores = hard_scores(test_rows, set(cfg["common_materials"]))
    ties = np.array([rng_for(seed, "language", "judge", t).random() for t in test_ids])
    hard = np.zeros(len(test_ids), dtype=bool)
    hard[np.lexsort((ties, -scores))[: int(round(cfg["fraction"] * len(test_ids)))]] = True
    return hard, scores


def _llm_judge(descriptions: list[str], s: dict, cache_dir: Path | None):
    """(answers, final replies) from the configured LLM, with one retry per unparseable reply."""
    backend = make_backend(s["hard_set"]["backend"], s)
    cache, tokens = ReplyCache(cache_dir), s["hard_set"]["max_new_tokens"]
    first = [judge_messages(d) for d in descriptions]
    replies = complete_cached(backend, first, tokens, cache)
    answers = [parse_judge_reply(r.text) if r.status == "ok" else "failed" for r in replies]
    again = [i for i, a in enumerate(answers) if a == "unparseable"]
    if again:
        log.info("%d unparseable judge replies; asking once more", len(again))
        retry = complete_cached(
            backend, [judge_retry_messages(first[i], replies[i].text) for i in again], tokens, cache
        )
        for i, r in zip(again, retry):
            replies[i] = r
            answers[i] = parse_judge_reply(r.text) if r.status == "ok" else "failed"
    return answers, [r.text if r.status == "ok" else r.status for r in replies]


def answer_shares(answers: list[str]) -> dict[str, float]:
    """The share of each of :data:`ANSWERS` among ``answers`` (all 0 for none)."""
    return {a: answers.count(a) / len(answers) if answers else 0.0 for a in ANSWERS}


def is_degenerate(answers: list[str]) -> bool:
    """One answer for at least :data:`DEGENERATE_SHARE` of ``answers`` (a judge that does not select)."""
    return bool(answers) and max(answer_shares(answers).values()) >= DEGENERATE_SHARE


def degenerate_note(answers: list[str], backend: str) -> str | None:
    """The warning for a degenerate distribution of ``answers`` (None when it is not)."""
    if not is_degenerate(answers):
        return None
    shares = ", ".join(f"{a} {100 * v:.0f}%" for a, v in answer_shares(answers).items() if v)
    return (
        f"the {backend} judge's answers on the {len(answers)} test instances are degenerate ({shares}): "
        f"the hard set is {'nearly all' if answers.count('A') > len(answers) / 2 else 'nearly none'} of "
        "the test set, not a selection"
    )


def agreement(hard: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """(share of instances where the hard flags agree, Cohen's kappa) of ``hard`` against
    ``reference``; kappa is nan where chance agreement is already certain (both constant, equal)."""
    hard, reference = np.asarray(hard, bool), np.asarray(reference, bool)
    observed = float(np.mean(hard == reference))
    chance = float(hard.mean() * reference.mean() + (1 - hard.mean()) * (1 - reference.mean()))
    return observed, (observed - chance) / (1 - chance) if chance < 1 else float("nan")


def judge_report(splits: pa.Table, instances: pa.Table, cfg: dict, seed: int) -> dict[str, float]:
    """Metrics of the judged test set of ``splits`` (from :func:`judge_hard_set`): ``share.<answer>``,
    ``degenerate`` (1 or 0, and a logged warning) and, for an LLM judge, ``agreement_with_rules``
    and ``kappa_with_rules``: its hard set against the rules judge's on the same test instances
    (``instances``: INSTANCES rows covering them; ``cfg``: the ``language`` section)."""
    s = settings(cfg)
    test = splits.filter(pc.equal(splits.column("split"), "test"))
    answers = test.column("judge_answer").to_pylist()
    backend = s["hard_set"]["backend"]
    report = {f"share.{a}": v for a, v in answer_shares(answers).items()}
    note = degenerate_note(answers, backend)
    report["degenerate"] = float(note is not None)
    if note:
        log.warning("%s", note)
    if backend != "rules" and answers:
        ids = test.column("instance_id").to_pylist()
        row_of = {t: i for i, t in enumerate(instances.column("instance_id").to_pylist())}
        rules_hard, _ = _rules_judge(
            instances.take(pa.array([row_of[t] for t in ids], pa.int64())), ids, s["hard_set"], seed
        )
        share, kappa = agreement(np.array(test.column("hard").to_pylist()), rules_hard)
        log.info(
            "%s judge vs the rules judge on %d test instances: hard-set agreement %.3f, kappa %.3f",
            backend,
            len(ids),
            share,
            kappa,
        )
        report["agreement_with_rules"] = share
        if np.isfinite(kappa):
            report["kappa_with_rules"] = kappa
    return report


# the splits judged, each on its own: the test set's hard set is scored, the validation set's is
# read by the choices made by comparing runs (issue 36), which never read the test set
JUDGED_SPLITS = ("test", "val")


def judge_hard_set(
    splits: pa.Table, language: pa.Table, instances: pa.Table, cfg: dict, seed: int, cache_dir: Path | None
) -> pa.Table:
    """``splits`` (from :func:`split_instances`) with the test and the validation set judged, each
    on its own (JUDGED_SPLITS; the rules judge's hard set is the top fraction of each), and ``hard`` set.

    ``language``: LANGUAGE rows (the summaries judged by LLM backends); ``instances``: INSTANCES
    rows (the rules judge's physics, and paragraphs for instances without a usable summary).
    """
    s = settings(cfg)
    kind = s["hard_set"]["backend"]
    out = splits.select(SPLITS.names).to_pydict()
    row_of = {t: i for i, t in enumerate(instances.column("instance_id").to_pylist())}
    for name in JUDGED_SPLITS:
        judged = [i for i, split in enumerate(out["split"]) if split == name]
        ids = [out["instance_id"][i] for i in judged]
        missing = [t for t in ids if t not in row_of]
        if missing:
            raise ValueError(f"{len(missing)} {name} instances absent from the instances table, e.g. {missing[0]}")
        rows = instances.take(pa.array([row_of[t] for t in ids], pa.int64()))
        if kind == "rules":
            hard, scores = _rules_judge(rows, ids, s["hard_set"], seed)
            answers = ["A" if h else "B" for h in hard]
            replies, judged_scores = [None] * len(judged), scores.tolist()
        else:
            columns = (language.column(c).to_pylist() for c in ("instance_id", "summary", "status"))
            summaries = {i: sm for i, sm, st in zip(*columns) if not st.startswith("failed")}
            descriptions = [summaries.get(t) or paragraph(row) for t, row in zip(ids, rows.to_pylist())]
            answers, replies = _llm_judge(descriptions, s, cache_dir)
            hard = np.array([a == "A" for a in answers], dtype=bool)
            judged_scores = [None] * len(judged)
        for j, i in enumerate(judged):
            out["hard"][i] = bool(hard[j])
            out["judge_answer"][i] = answers[j]
            out["judge_backend"][i] = kind
            out["judge_score"][i] = judged_scores[j]
            out["judge_reply"][i] = replies[j]
        counts = {a: answers.count(a) for a in sorted(set(answers))}
        log.info("judged %d %s instances with %s: %s; hard set %d", len(judged), name, kind, counts, int(hard.sum()))
    return pa.table(out, schema=SPLITS)
