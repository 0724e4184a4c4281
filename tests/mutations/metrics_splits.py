"""Mutations of metrics_splits (see tests/mutations/__init__.py)."""

from . import Mutation

SPLITS = "tests/test_language_splits.py"
METRICS = "tests/test_metrics.py"
TABLES = "tests/test_evaluation_tables.py"

MUTATIONS: list[Mutation] = [
    Mutation(
        "split_by_object_keyed_by_instance",  # an object's instances land in different splits
        "language/splits.py",
        "split = assign_objects(_category_of(instances), s, seed)\n        labels = [split[o] for o in objects]",
        "split = assign(ids, s, seed)\n        labels = [split[i] for i in ids]",
        (f"{SPLITS}::test_by_object_the_object_sets_are_disjoint_cover_all_and_have_exact_counts",),
    ),
    Mutation(
        "split_test_count_truncated",  # int(n * test) instead of round: 13 at 0.2 gives 2 test, not 3
        "language/splits.py",
        'n_test = int(round(n * fractions["test"]))',
        'n_test = int(n * fractions["test"])',
        (f"{SPLITS}::test_by_instance_the_instance_sets_are_disjoint_with_exact_counts_rounding_up",),
    ),
    Mutation(
        "split_val_count_truncated",  # int(n * val) instead of round: 37 objects at 0.1 give 3 val, not 4
        "language/splits.py",
        'min(int(round(n * fractions["val"])), n - n_test)',
        'min(int(n * fractions["val"]), n - n_test)',
        (f"{SPLITS}::test_by_object_the_object_sets_are_disjoint_cover_all_and_have_exact_counts",),
    ),
    Mutation(
        "split_accepts_negative_fractions",  # only the sum is checked: train 1.2, val -0.2 passes
        "language/splits.py",
        "if any(float(fractions[k]) < 0 for k in SPLIT_NAMES) or not np.isclose",
        "if not np.isclose",
        (f"{SPLITS}::test_fractions_that_do_not_sum_to_one_or_are_negative_raise",),
    ),
    Mutation(
        "top_k_reads_k_plus_one_ranks",  # off by one: a success at rank k (the (k+1)-th trial) counts
        "evaluation/tables.py",
        'df[(df["rank"] < top_k) & df["success"]]',
        'df[(df["rank"] <= top_k) & df["success"]]',
        (f"{TABLES}::test_top_k_counts_any_success_among_the_first_k_ranks_only",),
    ),
    Mutation(
        "auc_judd_ties_count_as_above",  # a prediction tied with a fixation ranks below it: optimistic
        "metrics.py",
        'above = n_fix - np.searchsorted(fix_sorted, other, side="right")',
        'above = n_fix - np.searchsorted(fix_sorted, other, side="left")',
        (f"{METRICS}::test_auc_judd_all_tied_maps",),
    ),
    Mutation(
        "wilson_centre_without_the_half",  # centre (p + z^2 / n) / (1 + z^2 / n): shifted up
        "evaluation/tables.py",
        "centre = (p + z * z / (2 * n)) / (1 + z * z / n)",
        "centre = (p + z * z / n) / (1 + z * z / n)",
        (f"{TABLES}::test_wilson_edges_match_the_closed_form",),
    ),
    Mutation(
        "zero_map_stays_zero",  # a map summing to 0 is left at 0 instead of made uniform
        "metrics.py",
        "return np.where(s > 0, m / np.where(s > 0, s, 1.0), 1.0 / m.shape[-1])",
        "return np.where(s > 0, m / np.where(s > 0, s, 1.0), 0.0)",
        (f"{METRICS}::test_zero_maps_become_uniform",),
    ),
]
