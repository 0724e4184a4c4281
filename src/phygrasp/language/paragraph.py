"""The deterministic input paragraph of one instance (paper §III-C, Listing 2's "Input").

Field order as in the paper: object name; part names; each part's material; frictions; densities;
fragility words; then, only for instances that carry them, the per-part grasp probabilities::

    There is a faucet, it has several parts including a switch, a frame, and a spout. The material
    of each part is plastic, brass, and fiberglass, with friction: 0.4, 0.38, 0.6, density: 1400,
    8530, 2020, fragility: normal, tough, normal.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence

from phygrasp.materials import FRAGILITY_WORDS


def words(identifier: str) -> str:
    """A lower_snake_case identifier as prose: ``"pill_bottle"`` -> ``"pill bottle"``."""
    return " ".join(identifier.replace("_", " ").replace("-", " ").split())


def part_labels(names: Sequence[str]) -> list[str]:
    """Part names as prose, numbered where a name repeats (``leg 1``, ``leg 2``) so each is unique."""
    counts = Counter(names)
    seen: Counter = Counter()
    labels = []
    for name in names:
        seen[name] += 1
        labels.append(words(name) if counts[name] == 1 else f"{words(name)} {seen[name]}")
    return labels


def article(noun: str) -> str:
    """``"a"`` or ``"an"`` for ``noun`` (by its first letter; enough for part and object names)."""
    return "an" if noun[:1].lower() in "aeiou" else "a"


def enumerate_words(items: Sequence[str]) -> str:
    """``a``; ``a and b``; ``a, b, and c`` (serial comma, as in the paper's example)."""
    items = list(items)
    if len(items) <= 2:
        return " and ".join(items)
    return ", ".join(items[:-1]) + ", and " + items[-1]


def _num(x: float, digits: int) -> str:
    return f"{round(float(x), digits):g}"


def paragraph(row: Mapping) -> str:
    """The paragraph for one INSTANCES row (a mapping of its columns)."""
    obj = words(row["category"])
    labels = part_labels(row["part_names"])
    n = len(labels)
    parts = enumerate_words([f"{article(p)} {p}" for p in labels])
    if n == 1:
        lead = f"There is {article(obj)} {obj}, it has one part: {parts}."
        material = f"The material of the part is {row['part_material'][0]}"
    else:
        lead = f"There is {article(obj)} {obj}, it has several parts including {parts}."
        material = f"The material of each part is {enumerate_words(list(row['part_material']))}"
    friction = ", ".join(_num(x, 2) for x in row["part_friction"])
    density = ", ".join(_num(x, 0) for x in row["part_density"])
    fragility = ", ".join(FRAGILITY_WORDS[int(f)] for f in row["part_fragility"])
    text = f"{lead} {material}, with friction: {friction}, density: {density}, fragility: {fragility}."
    if row["has_preference"]:
        prefs = ", ".join(_num(p, 2) for p in row["part_preference"])
        text += f" The human grasp probability of each part is {prefs}."
    return text
