"""The README's header -> source table is complete and true (tools/check_layout.py)."""
import subprocess
import sys

from conftest import REPO


def test_readme_layout_table_matches_the_tree():
    p = subprocess.run([sys.executable, str(REPO / "tools" / "check_layout.py"), str(REPO)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "0 problem(s)" in p.stdout
