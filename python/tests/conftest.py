"""Shared fixtures of the Python tests (run by ctest: see python/CMakeLists.txt).

Environment: PYTHONPATH holds the build tree's package, DTMR_CLI the `dtmr` program (the peer the
Python results are compared with), DTMR_SOURCE_DIR the source tree, DTMR_CORRIDOR_MODEL the model
of tests/recovery/data/corridor.yaml that the ctest fixture recovery_train_corridor trains once
(`dtmr train --seed 3`) for the C++ recovery tests and these.
"""
import csv
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import dtmr

SOURCE_DIR = Path(os.environ.get("DTMR_SOURCE_DIR", Path(__file__).resolve().parents[2]))
TINY = Path(__file__).resolve().parent / "data" / "tiny.yaml"
CORRIDOR = SOURCE_DIR / "tests" / "recovery" / "data" / "corridor.yaml"


def cli_path():
    path = os.environ.get("DTMR_CLI")
    if not path or not Path(path).exists():
        pytest.skip("DTMR_CLI (the dtmr program) is not set; run the tests through ctest")
    return path


def run_cli(*args, check=True):
    """Runs `dtmr ARGS...`; returns the CompletedProcess (text)."""
    result = subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError(f"dtmr {' '.join(map(str, args))} exited {result.returncode}:\n"
                             f"{result.stderr}")
    return result


def read_csv(path):
    """A CSV file as (header, rows of strings)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def csv_columns(path, names, dtype=float):
    header, rows = read_csv(path)
    return np.array([[dtype(r[header.index(n)]) for n in names] for r in rows])


@pytest.fixture(scope="session")
def tiny_path():
    return TINY


@pytest.fixture(scope="session")
def tiny():
    return dtmr.Scenario.load(TINY)


@pytest.fixture(scope="session")
def paper_sim():
    return dtmr.Scenario.load(SOURCE_DIR / "scenarios" / "paper_sim.yaml")


# Two fit and two calibration episodes per label: a model in seconds, calibrated for tiny.yaml's
# plausible-set miscoverage TINY_ALPHA = 0.5 only. The max tubes: conformal ones need more
# calibration episodes for any useful alpha, and with so few episodes some controller-failure
# pair has no calibration plan at all (the joint-conformal bounds.json then has an empty scale for
# that pair, which the strict loader refuses: reach/deviation_bounds.cpp, reported to the lead).
TRAIN_ARGS = dict(episodes=2, calibration_episodes=2, seed=7, bounds="max")
TINY_ALPHA = 0.5


@pytest.fixture(scope="session")
def corridor():
    return dtmr.Scenario.load(CORRIDOR)


@pytest.fixture(scope="session")
def corridor_model_dir():
    """The ctest fixture's model of corridor.yaml (skips outside ctest, fails if it is missing)."""
    path = os.environ.get("DTMR_CORRIDOR_MODEL")
    if not path:
        pytest.skip("DTMR_CORRIDOR_MODEL is not set; run the tests through ctest")
    assert (Path(path) / "manifest.json").exists(), \
        f"{path}: no model (the ctest fixture recovery_train_corridor trains it)"
    return Path(path)


@pytest.fixture(scope="session")
def corridor_model(corridor_model_dir, corridor):
    return dtmr.Model.load(corridor_model_dir, corridor)


@pytest.fixture(scope="session")
def tiny_model_dir(tmp_path_factory, tiny):
    """A model of tiny.yaml trained from Python (TRAIN_ARGS) and saved."""
    model = dtmr.train(tiny, threads=2, **TRAIN_ARGS)
    out = tmp_path_factory.mktemp("model")
    model.save(out)
    return out


@pytest.fixture(scope="session")
def tiny_model(tiny_model_dir, tiny):
    return dtmr.Model.load(tiny_model_dir, tiny)


def ticks_during(call):
    """Runs call() in another thread and counts how often this thread wakes from 10 ms sleeps
    meanwhile; returns (ticks, seconds the call took). Were the GIL held for the whole call, this
    thread could not run at all until it returned (at most a tick or two around the call)."""
    done, took = threading.Event(), []

    def work():
        t0 = time.monotonic()
        call()
        took.append(time.monotonic() - t0)
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    ticks = 0
    while not done.is_set():
        time.sleep(0.01)
        ticks += 1
    worker.join()
    return ticks, took[0]


def ticks_during_long(make_call, at_least, max_doublings=6):
    """ticks_during(make_call(scale)) for scale 1, 2, 4, ... until the call lasts at_least seconds
    (a fast machine finishes a fixed workload too soon to tell); returns (ticks, seconds) of the
    last try."""
    scale = 1
    for _ in range(max_doublings + 1):
        ticks, seconds = ticks_during(make_call(scale))
        if seconds >= at_least:
            break
        scale *= 2
    return ticks, seconds
