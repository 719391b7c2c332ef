"""The example script runs headless and draws the figure (on the tiny scenario, to stay quick)."""
import subprocess
import sys
from pathlib import Path

import matplotlib.image

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "recovery_figure.py"
TINY = Path(__file__).resolve().parent / "data" / "tiny.yaml"


def test_example_draws_the_trajectory_figure(tmp_path):
    out = tmp_path / "figure.png"
    result = subprocess.run([sys.executable, str(EXAMPLE), "--scenario", str(TINY), "--failure",
                             "wind", "--episodes", "1", "--threads", "2", "--out", str(out)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "full approach" in result.stdout
    image = matplotlib.image.imread(out)
    assert image.shape[0] > 500 and image.shape[1] > 800
