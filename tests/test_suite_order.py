"""The suite's own order: the files conftest deals out first exist and are named once."""

from pathlib import Path

from conftest import LONGEST_FIRST


def test_the_longest_files_named_first_are_test_files_of_the_suite():
    here = Path(__file__).resolve().parent
    files = {path.name for path in here.glob("test_*.py")}
    assert len(set(LONGEST_FIRST)) == len(LONGEST_FIRST)
    assert set(LONGEST_FIRST) <= files, sorted(set(LONGEST_FIRST) - files)
