"""The paper's reported numbers (Tables I to IV), typed from the paper, and the column layout our
tables share with them. Never computed, never mixed into ours: the tables write them as a separately
labelled block (``source`` = "paper").

    paper_table(values)       -> DataFrame of Table I or III in our success-table layout
    paper_challenge_table()   -> DataFrame of Table IV in our challenge-table layout
"""

from __future__ import annotations

import pandas as pd

# the success tables' columns: (set, top-k)
COLUMNS = [("general", 1), ("general", 5), ("hard", 1), ("hard", 5)]
# the paper's Table IV objects -> the challenge pattern each stands for (phygrasp.materials.challenge)
PAPER_PATTERN = {"banana": "fragile_body", "hammer": "heavy_end", "bottle": "slippery_body"}
# our method (display name) -> the paper's row it stands beside (our stand-ins included)
PAPER_ROW = {
    "Analytical (upper bound)": "Analytical",
    "Contact-GraspNet (ACRONYM weights)": "GraspNet",
    "VGN (retrained on our data)": "VGN",
}
# paper Table I / III: general top-1, top-5, hard top-1, top-5 (%)
PAPER_TABLE_I = {
    "Analytical": (78.0, 92.1, 70.0, 87.6),
    "GraspNet": (56.4, 83.2, 50.5, 77.6),
    "VGN": (34.1, 45.9, 33.6, 43.5),
    "PhyGrasp": (61.5, 86.0, 59.7, 79.2),
}
PAPER_TABLE_III = {
    "w/o Local": (46.4, 81.3, 44.6, 76.5),
    "w/o Global": (60.2, 86.3, 53.5, 79.4),
    "w/o Language": (61.0, 86.7, 55.1, 77.8),
    "PhyGrasp": (61.5, 86.0, 59.7, 79.2),
}
# paper Table IV (real robot, top-5 success over 5 trials): (banana, hammer, bottle, overall)
PAPER_TABLE_IV = {
    ("GraspNet", "normal"): (0.2, 0.2, 1.0, 0.5),
    ("GraspNet", "challenging"): (0.0, 0.2, 0.0, 0.2),
    ("PhyGrasp", "normal"): (0.4, 0.6, 1.0, 0.7),
    ("PhyGrasp", "challenging"): (0.6, 0.6, 1.0, 0.7),
}
# paper Table II: affordance map vs ground truth (KLD lower is better; SIM, AUC-Judd higher)
PAPER_TABLE_II = {"VGN": (5.2622, 0.4452, 0.5026), "PhyGrasp": (0.3783, 0.7306, 0.8545)}


def paper_table(values: dict[str, tuple]) -> pd.DataFrame:
    """The paper's reported numbers in the same layout (source "paper")."""
    rows = []
    for name, vals in values.items():
        row = {"source": "paper", "method": name}
        for (subset, k), v in zip(COLUMNS, vals):
            row[f"{subset}_top{k}_rate"] = v
            row[f"{subset}_top{k}"] = f"{v:.1f}"
        rows.append(row)
    return pd.DataFrame(rows)


def paper_challenge_table(top_k: int = 5) -> pd.DataFrame:
    """The paper's real-robot Table IV (success fractions as %), source "paper": each object's
    number in its pattern's top-``top_k`` column (its success over five trials); the overall dropped."""
    rows = []
    for (name, condition), vals in PAPER_TABLE_IV.items():
        row = {"source": "paper", "method": name, "condition": condition}
        for obj, v in zip(PAPER_PATTERN, vals):
            col = f"{PAPER_PATTERN[obj]}_top{top_k}"
            row[f"{col}_rate"] = 100.0 * v
            row[col] = f"{100.0 * v:.0f}"
        rows.append(row)
    return pd.DataFrame(rows)
