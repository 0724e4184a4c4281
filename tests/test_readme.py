"""The README's generated blocks: well-formed, and the committed benchmark table is a copy of
bench/RESULTS.md (the results block's source lives under results/, written by the DAG)."""

import importlib.util

from conftest import REPO

spec = importlib.util.spec_from_file_location("sync_readme", REPO / "scripts" / "sync_readme.py")
sync_readme = importlib.util.module_from_spec(spec)
spec.loader.exec_module(sync_readme)


def test_blocks_are_replaced_by_their_sources_and_missing_ones_kept(tmp_path):
    (tmp_path / "a.md").write_text("| x |\n|---|\n| 1 |\n")
    text = "intro\n<!-- BEGIN generated: a.md -->\nold\n<!-- END generated -->\nmid\n<!-- BEGIN generated: b.md -->\nkept\n<!-- END generated -->\n"
    new, missing = sync_readme.sync(text, tmp_path)
    assert new == (
        "intro\n<!-- BEGIN generated: a.md -->\n| x |\n|---|\n| 1 |\n<!-- END generated -->\nmid\n"
        "<!-- BEGIN generated: b.md -->\nkept\n<!-- END generated -->\n"
    )
    assert missing == ["b.md"]
    assert sync_readme.sync(new, tmp_path)[0] == new  # idempotent


def test_readme_has_the_generated_blocks_and_the_benchmark_block_is_current():
    text = (REPO / "README.md").read_text()
    sources = [m["src"] for m in sync_readme.BLOCK.finditer(text)]
    assert sources == [
        "results/tables/summary.md",
        "results/tables/steering.md",
        "results/tables/scaling.md",
        "results/features/language_probe.md",
        "results/tables/language_choice.md",
        "results/tables/time_profile.md",
        "bench/RESULTS.md",
    ]
    assert text.count("<!-- BEGIN generated:") == text.count("<!-- END generated -->") == len(sources)
    block = next(m for m in sync_readme.BLOCK.finditer(text) if m["src"] == "bench/RESULTS.md")
    assert block["body"].rstrip("\n") == (REPO / "bench" / "RESULTS.md").read_text().rstrip("\n")
