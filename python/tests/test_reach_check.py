"""dtmr.reach (exact reachable sets, decided against the map, with witnesses checked here in
exact rational arithmetic) and dtmr.check (the independent checker) on `dtmr certify`'s
certificates."""
import csv
import json
from fractions import Fraction

import numpy as np
import pytest

import dtmr
from dtmr import reach
from conftest import TINY, run_cli


@pytest.fixture(scope="module")
def episode(tiny):
    return dtmr.simulate(tiny, failure="wind", seed=2)


def test_motion_bounds_are_exact(tiny):
    b = reach.motion_bounds(tiny, "wind")
    assert all(isinstance(v, Fraction) for v in b.values())
    assert b["dt"] == Fraction(0.1)
    assert b["chord_margin"] == b["dt"] ** 2 * b["speed"] * b["turn_rate"] / 8
    with pytest.raises(dtmr.InputError, match="gale"):
        reach.motion_bounds(tiny, "gale")


def test_reachable_set_of_a_plan(tiny, tiny_model, episode):
    plan = episode.plans[20]
    rs = reach.reachable_set_for(tiny, tiny_model, "c0", "wind", plan)
    N = tiny.horizon_steps
    assert len(rs) == N and len(rs.pieces) == N
    sx, sy = tiny_model.sigma("c0", "wind")
    margin = reach.motion_bounds(tiny, "wind")["chord_margin"]
    s = Fraction(tiny.robot["radius"]) + margin
    boxes = rs.boxes
    np.testing.assert_array_equal(boxes["center"], plan[:, :2])
    # Piece k is the hull of boxes k and k+1: every box corner is in the piece's bounding box.
    for k in (0, N // 2, N - 1):
        xs = [p[0] for p in rs.piece_exact(k)]
        ys = [p[1] for p in rs.piece_exact(k)]
        for j in (k, k + 1):
            hx, hy = Fraction(sx[j]) + s, Fraction(sy[j]) + s
            cx, cy = Fraction(plan[j, 0]), Fraction(plan[j, 1])
            assert min(xs) <= cx - hx and cx + hx <= max(xs)
            assert min(ys) <= cy - hy and cy + hy <= max(ys)
    short = reach.reachable_set_for(tiny, tiny_model, "c0", "wind", plan, steps=5)
    assert len(short) == 5


def check_separations(rs, result, free):
    """Every separating line, checked in exact rational arithmetic; returns how many."""
    parts = [[(Fraction(x), Fraction(y)) for x, y in p] for p in free.parts]
    for w in result["separations"]:
        a, b, c = w["a"], w["b"], w["c"]
        piece = [a * x + b * y for x, y in rs.piece_exact(w["piece"])]
        part = [a * x + b * y for x, y in parts[w["part"]]]
        # a x + b y <= c over the piece and >= c over the part, strict on one side.
        assert max(piece) <= c <= min(part) and (max(piece) < c or c < min(part))
    return len(result["separations"])


def test_safe_verdict_with_exact_separating_lines(tiny, episode):
    free = reach.FreeSpace(tiny)
    # A diagonal plan past the pillar's corner (4.5, -2.2): the pieces' bounding boxes meet the
    # pillar's, the pieces do not, so the verdict rests on separating lines.
    plan = np.array([[4.0, -2.5], [4.3, -2.2], [4.6, -1.9]])
    rs = reach.reachable_set(plan, [0.0] * 3, [0.0] * 3, 0.05)
    r = reach.decide(rs, free, witnesses=True)
    assert r["verdict"] == "safe" and r["exact_tests"] > 0
    assert check_separations(rs, r, free) > 0
    assert r == reach.decide(rs, tiny, witnesses=True)   # a Scenario works as the map
    # The episode's plans, inflated a little.
    for k in range(0, len(episode), 10):
        sigma = np.full(episode.plan_lengths[k], 0.05)
        rs = reach.reachable_set(episode.plans[k], sigma, sigma, tiny.robot["radius"],
                                 Fraction(1, 1000))
        r = reach.decide(rs, free, witnesses=True)
        assert r["verdict"] in ("safe", "unsafe") and r["summary"]
        if r["verdict"] == "safe":
            check_separations(rs, r, free)


def test_unsafe_verdict_with_an_exact_collision_witness(tiny):
    # A plan straight down into the pillar [4.5, 7.5] x [-3, -2.2].
    plan = np.column_stack([np.full(6, 6.0), np.linspace(-1.0, -2.0, 6)])
    rs = reach.reachable_set(plan, np.zeros(6), np.zeros(6), tiny.robot["radius"], 0.0)
    r = reach.decide(rs, tiny)
    assert r["verdict"] == "unsafe" and r["collision"] is not None
    x, y = r["collision"]["point"]
    assert r["collision"]["part"] >= 0
    assert Fraction(4.5) <= x <= Fraction(7.5) and Fraction(-3) <= y <= Fraction(-2.2)
    assert 0 <= r["collision"]["lambda"] <= 1
    # Touching counts: a robot whose footprint edge reaches y = -2.2 exactly collides.
    touch = np.array([[6.0, -2.2 + 0.25], [6.0, -2.2 + 0.25]])
    assert reach.decide(reach.reachable_set(touch, [0, 0], [0, 0], 0.25), tiny)["verdict"] \
        == "unsafe"
    clear = np.array([[6.0, -2.2 + 0.5], [6.0, -2.2 + 0.5]])
    assert reach.decide(reach.reachable_set(clear, [0, 0], [0, 0], 0.25), tiny)["verdict"] \
        == "safe"


def test_bad_reachable_set_input(tiny):
    with pytest.raises(ValueError):
        reach.reachable_set(np.zeros((3, 2)), [0.1] * 2, [0.1] * 3, 0.3)
    with pytest.raises(ValueError):
        reach.reachable_set(np.zeros((3, 2)), [-0.1] * 3, [0.1] * 3, 0.3)
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        reach.reachable_set(np.zeros((3, 4)), [0.1] * 3, [0.1] * 3, 0.3)
    with pytest.raises(ValueError, match="chord_margin"):
        reach.reachable_set(np.zeros((3, 2)), [0.1] * 3, [0.1] * 3, 0.3, "wide")


@pytest.fixture(scope="module")
def certificates(tiny_model_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("certify")
    run_cli("certify", "--scenario", TINY, "--model", tiny_model_dir, "--out", out, "--stride", 40)
    with open(out / "verdicts.csv", newline="") as f:
        verdicts = {r["certificate"]: r["verdict"] for r in csv.DictReader(f) if r["certificate"]}
    assert verdicts
    return out, verdicts


def test_certificates_are_valid(certificates, tiny, tiny_model):
    out, verdicts = certificates
    # The trusted inputs as `dtmr trusted` writes them, apart from the certificates.
    trusted_file = out.parent / (out.name + "-trusted.json")
    run_cli("trusted", "--scenario", TINY, "--bounds", out / "bounds.json", "--out", trusted_file)
    for name, verdict in verdicts.items():
        r = dtmr.check(out / name, trusted=tiny, bounds=tiny_model)
        assert r["status"] == "valid" and r["valid"], r["reason"]
        assert r["verdict"] == verdict
        # The trusted files of CERT_DIR, and no trusted inputs at all, give the same verdict.
        again = dtmr.check(str(out / name), trusted=trusted_file, bounds=out / "bounds.json")
        assert again["valid"] and again["verdict"] == verdict
        assert dtmr.check(json.loads((out / name).read_text()))["valid"]
    cli = run_cli("check", "--scenario", TINY, "--bounds", out / "bounds.json",
                  *[out / n for n in verdicts], check=False)
    assert cli.returncode == 0


def test_tampered_and_unreadable_certificates(certificates, tiny, tiny_model, tmp_path):
    out, verdicts = certificates
    name = next(iter(verdicts))
    cert = json.loads((out / name).read_text())
    cert["sigma_x"][-1] = "0"
    r = dtmr.check(cert, trusted=tiny, bounds=tiny_model)
    assert r["status"] == "invalid" and not r["valid"] and "sigma" in r["reason"]
    garbage = tmp_path / "garbage.json"
    garbage.write_text("{ not json")
    assert dtmr.check(garbage)["status"] == "unreadable"
    bad_trusted = tmp_path / "trusted.json"
    bad_trusted.write_text('{"format": "something else"}')
    with pytest.raises(dtmr.InputError) as info:
        dtmr.check(out / name, trusted=bad_trusted, bounds=tiny_model)
    assert info.value.file == str(bad_trusted)
    with pytest.raises(dtmr.InputError):
        dtmr.check(tmp_path / "absent.json")
    with pytest.raises(ValueError, match="need trusted bounds"):
        dtmr.check(out / name, trusted=tiny)
