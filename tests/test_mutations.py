"""Every mutation in tests/mutations (a weakened decision of the science) fails a test, and the
unmutated copy that the mutations are applied to passes those same tests from the copy."""

import pytest
from mutations import MUTATIONS, copy_source, environment, run, run_tests

pytestmark = pytest.mark.mutation


def test_the_copy_is_what_the_tests_import_and_passes_them(tmp_path):
    import subprocess
    import sys

    root = copy_source(tmp_path)
    imported = subprocess.run(
        [sys.executable, "-c", "import phygrasp; print(phygrasp.__file__)"],
        env=environment(root),
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert imported == str(root / "phygrasp" / "__init__.py")
    tests = tuple(dict.fromkeys(t for m in MUTATIONS for t in m.tests))
    proc = run_tests(root, tests)
    assert proc.returncode == 0, proc.stdout[-3000:]


@pytest.mark.parametrize("mutation", MUTATIONS, ids=[m.name for m in MUTATIONS])
def test_the_mutation_fails_a_test(mutation, tmp_path):
    proc = run(mutation, tmp_path)
    assert proc.returncode == 1, f"pytest exit {proc.returncode}:\n{proc.stdout[-3000:]}\n{proc.stderr[-2000:]}"
