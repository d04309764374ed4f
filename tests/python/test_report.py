"""python -m turbojav.report: the whole study on the bundled campaign, and clear degradation when
the engine is missing."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

from turbojav import report

SECTIONS = ["## 1. Aerodynamic coefficients", "## 2. Release conditions", "## 3. Fig. 3",
            "## 4. Closing the loop", "## 5. Optimal release and Fig. 4",
            "## 6. Release scatter at the campaign's median release"]


def _links(md_text):
    return re.findall(r"\]\(([^)]+)\)", md_text)


def test_full_report(tmp_path, data_dir):
    out = tmp_path / "rep"
    p = subprocess.run([sys.executable, "-m", "turbojav.report", str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    text = (out / "report.md").read_text()
    for s in SECTIONS:
        assert s in text, s
    assert "Not available" not in text and "Failed" not in text
    links = _links(text)
    figs = [l for l in links if l.endswith(".png")]
    assert len(figs) >= 7, figs
    for l in links:
        assert (out / l).is_file(), f"broken link {l}"
    # The closed-loop finding carries before/after numbers.
    assert re.search(r"\| median abs distance error \[%\] \| [0-9.]+ \| [0-9.]+ \|", text)
    assert "pitch_damping_quadratic" in text


def test_report_without_engine(tmp_path, data_dir, monkeypatch):
    monkeypatch.setattr(report, "core", lambda: None)
    path, failures = report.write_report(tmp_path / "r", data_dir / "campaign")
    text = Path(path).read_text()
    assert failures == []
    assert text.count("Not available yet") == len(SECTIONS)
    assert "turbojav_core is not built or installed" in text
    assert "pip install ." in text  # the fix, not a numpy stand-in


def test_report_bad_campaign(tmp_path):
    with pytest.raises(Exception, match="throws.csv"):
        report.write_report(tmp_path / "r", tmp_path / "no_campaign")
