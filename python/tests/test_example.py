"""The example script runs headless and draws the figure: on the corridor model of the ctest
fixture, and training a thin model of the tiny scenario itself (to stay quick)."""
import subprocess
import sys
from pathlib import Path

import matplotlib.image

from conftest import CORRIDOR, TINY, TINY_ALPHA, TRAIN_ARGS

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "recovery_figure.py"


def run_example(tmp_path, *args):
    out = tmp_path / "figure.png"
    result = subprocess.run([sys.executable, str(EXAMPLE), *map(str, args), "--failure", "wind",
                             "--threads", "2", "--out", str(out)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "full approach" in result.stdout
    image = matplotlib.image.imread(out)
    assert image.shape[0] > 500 and image.shape[1] > 800


def test_example_draws_the_figure_of_a_trained_model(tmp_path, corridor_model_dir):
    run_example(tmp_path, "--scenario", CORRIDOR, "--model", corridor_model_dir)


def test_example_trains_a_model(tmp_path):
    run_example(tmp_path, "--scenario", TINY, "--episodes", TRAIN_ARGS["episodes"],
                "--calibration-episodes", TRAIN_ARGS["calibration_episodes"],
                "--bounds", TRAIN_ARGS["bounds"],
                "--plausible-alpha", TINY_ALPHA)
