"""Staged cache folders: a reader sees the whole folder or none of it."""

import pytest

from phygrasp.staging import staged_folder


def test_a_folder_appears_whole_only_when_its_block_ends_cleanly(tmp_path):
    target = tmp_path / "cache" / "entry"
    with pytest.raises(RuntimeError):
        with staged_folder(target) as tmp:
            (tmp / "half.txt").write_text("x")
            raise RuntimeError("the writer failed half-way")
    assert not target.exists() and list(target.parent.iterdir()) == []  # nothing staged is left either
    with staged_folder(target) as tmp:
        (tmp / "a.txt").write_text("first")
        assert not target.exists()  # not visible while being written
    assert (target / "a.txt").read_text() == "first"


def test_a_second_writer_is_refused_and_the_first_folder_kept(tmp_path):
    target = tmp_path / "entry"
    with staged_folder(target) as tmp:
        (tmp / "a.txt").write_text("first")
    with pytest.raises(OSError):
        with staged_folder(target) as tmp:
            (tmp / "a.txt").write_text("second")
    assert (target / "a.txt").read_text() == "first"
    assert [p.name for p in tmp_path.iterdir()] == ["entry"]
