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
from conftest import TINY, TRAIN_ARGS, run_cli, ticks_during


@pytest.fixture(scope="module")
def episode(tiny):
    return dtmr.simulate(tiny, failure="wind", seed=2)


@pytest.fixture(scope="module")
def tiny_chord_model(tiny):
    """tiny.yaml's model with its tubes along and across the plans' chords."""
    return dtmr.train(tiny, threads=2, frame="plan-chord", **TRAIN_ARGS)


def test_motion_bounds_are_exact(tiny):
    b = reach.motion_bounds(tiny, "wind")
    assert all(isinstance(v, Fraction) for v in b.values())
    assert b["dt"] == Fraction(0.1)
    assert b["chord_margin"] == b["dt"] ** 2 * b["speed"] * b["turn_rate"] / 8
    with pytest.raises(dtmr.InputError, match="gale"):
        reach.motion_bounds(tiny, "gale")


def inside_convex(point, polygon):
    """Exact: the point is in the closed counter-clockwise convex polygon."""
    x, y = point
    n = len(polygon)
    for i in range(n):
        (ax, ay), (bx, by) = polygon[i], polygon[(i + 1) % n]
        if (bx - ax) * (y - ay) - (by - ay) * (x - ax) < 0:
            return False
    return True


def in_box(point, box):
    """Exact: the point is in the box {c + s d + t perp(d) : |s| <= a, |t| <= b}."""
    (cx, cy), (dx, dy) = box["center"], box["direction"]
    ux, uy = point[0] - cx, point[1] - cy
    along, across, d2 = ux * dx + uy * dy, -ux * dy + uy * dx, dx * dx + dy * dy
    return abs(along) <= box["a"] * d2 and abs(across) <= box["b"] * d2


def test_footprint_circumscribes_the_grown_disc(tiny):
    margin = reach.motion_bounds(tiny, "wind")["chord_margin"]
    grow = Fraction(tiny.robot["radius"]) + margin
    f = reach.footprint_for(tiny, "wind")
    assert f.name == "disc16" and f.chord_margin == margin and len(f.vertices) == 16
    v = f.vertices_exact()
    for i in range(len(v)):   # every edge line at distance >= r + m from the origin, exactly
        (ax, ay), (bx, by) = v[i], v[(i + 1) % len(v)]
        cross, dx, dy = ax * by - ay * bx, bx - ax, by - ay
        assert cross > 0 and cross * cross >= grow * grow * (dx * dx + dy * dy)
    square = reach.Footprint(tiny.robot["radius"], margin, "square")
    assert sorted(square.vertices_exact()) == sorted(
        (sx * grow, sy * grow) for sx in (-1, 1) for sy in (-1, 1))
    with pytest.raises(ValueError, match="footprint"):
        reach.Footprint(0.25, 0, "disc10")
    with pytest.raises(ValueError, match="chord_margin"):
        reach.Footprint(0.25, Fraction(-1, 10))


def check_piece_is_the_hull(rs, k):
    """Piece k is hull(box k u box k+1) + footprint, exactly: every vertex is a box corner plus a
    footprint vertex, and every such sum is in the piece."""
    piece = rs.piece_exact(k)
    offsets = rs.footprint.vertices_exact()
    sums = {(cx + ox, cy + oy) for j in (k, k + 1) for cx, cy in rs.box_exact(j)["corners"]
            for ox, oy in offsets}
    assert set(piece) <= sums
    assert all(inside_convex(p, piece) for p in sums)


@pytest.mark.parametrize("frame", ["axes", "plan-chord"])
def test_reachable_set_of_a_plan(tiny, tiny_model, tiny_chord_model, episode, frame):
    model = tiny_model if frame == "axes" else tiny_chord_model
    plan = episode.plans[20]
    # With two episodes per label, some pairs' tubes are unbounded at their last steps (no plan
    # reached them): the loop and the certifier call those 'unknown', reachable_set_for refuses.
    failure = next(f for f in ("wind", "steer", "nominal")
                   if np.all(np.isfinite(model.sigma("c0", f))))
    rs = reach.reachable_set_for(tiny, model, "c0", failure, plan)
    N = tiny.horizon_steps
    assert len(rs) == N and len(rs.pieces) == N and rs.frame == frame
    assert rs.footprint.name == "disc16"
    sa, sb = model.sigma("c0", failure)
    boxes = rs.boxes
    np.testing.assert_array_equal(boxes["center"], plan[:, :2])
    assert boxes["corners"].shape == (N + 1, 4, 2)
    for k in (0, N // 2, N - 1):
        check_piece_is_the_hull(rs, k)
    for j in (0, N // 2, N):
        box = rs.box_exact(j)
        if frame == "axes":
            assert box["direction"] == (1, 0)
            assert (box["a"], box["b"]) == (Fraction(sa[j]), Fraction(sb[j]))
        else:   # the plan's exact chord, the scales covering the sigmas exactly
            k = min(j, N - 1)
            assert box["direction"] == (Fraction(plan[k + 1, 0]) - Fraction(plan[k, 0]),
                                        Fraction(plan[k + 1, 1]) - Fraction(plan[k, 1]))
            d2 = box["direction"][0] ** 2 + box["direction"][1] ** 2
            assert box["a"] ** 2 * d2 >= Fraction(sa[j]) ** 2
            assert box["b"] ** 2 * d2 >= Fraction(sb[j]) ** 2
    short = reach.reachable_set_for(tiny, model, "c0", failure, plan,
                                    steps=reach.safety_steps(tiny))
    assert len(short) == reach.safety_steps(tiny) == 10
    # Unused sigmas past the pieces built may be unbounded.
    sa[-1] = np.inf
    assert len(reach.reachable_set(plan, sa, sb, 0.25, frame=frame, pieces=10)) == 10
    with pytest.raises(ValueError, match=r"sigma_a\[20\]"):
        reach.reachable_set(plan, sa, sb, 0.25, frame=frame)
    with pytest.raises(ValueError, match="N\\+1 rows"):
        reach.reachable_set_for(tiny, model, "c0", failure, plan[:5])
    with pytest.raises(KeyError, match="gale"):
        reach.reachable_set_for(tiny, model, "c0", "gale", plan)
    unbounded = [(c, f) for c in model.controllers for f in model.failures
                 if not np.all(np.isfinite(model.sigma(c, f)))]
    if unbounded:
        with pytest.raises(ValueError, match="unbounded"):
            reach.reachable_set_for(tiny, model, *unbounded[0], plan)


def check_separations(rs, result, free):
    """Every separating line, checked in exact rational arithmetic; returns how many."""
    for w in result["separations"]:
        a, b, c = w["a"], w["b"], w["c"]
        piece = [a * x + b * y for x, y in rs.piece_exact(w["piece"])]
        part = [a * x + b * y for x, y in free.part(w["obstacle"], w["part"])]
        # a x + b y <= c over the piece and >= c over the part, strict on one side.
        assert max(piece) <= c <= min(part) and (max(piece) < c or c < min(part))
    return len(result["separations"])


def test_safe_verdict_with_exact_separating_lines(tiny, episode):
    free = reach.FreeSpace(tiny)
    assert [p["obstacle"] for p in free.parts] == [0, 1] and free.workspace_convex
    # A diagonal plan past the pillar's corner (4.5, -2.2): the pieces' bounding boxes meet the
    # pillar's, the pieces do not, so the verdict rests on separating lines.
    plan = np.array([[4.0, -2.5], [4.3, -2.2], [4.6, -1.9]])
    for footprint in ("disc16", "square"):
        rs = reach.reachable_set(plan, [0.0] * 3, [0.0] * 3, 0.05, footprint=footprint)
        r = reach.decide(rs, free, witnesses=True)
        assert r["verdict"] == "safe" and r["exact_tests"] > 0 and r["collision"] is None
        assert check_separations(rs, r, free) > 0
        assert r == reach.decide(rs, tiny, witnesses=True)   # a Scenario works as the map
    # The episode's plans, inflated a little, in both frames.
    for k in range(0, len(episode), 10):
        n = episode.plan_lengths[k]
        sigma = np.full(n, 0.05)
        for frame in ("axes", "plan-chord"):
            rs = reach.reachable_set(episode.plans[k, :n], sigma, sigma, tiny.robot["radius"],
                                     Fraction(1, 1000), frame=frame)
            r = reach.decide(rs, free, witnesses=True)
            assert r["verdict"] in ("safe", "unsafe") and r["summary"]
            if r["verdict"] == "safe":
                check_separations(rs, r, free)


def check_collision(rs, result, free):
    """The collision witness, exactly: the point is (1 - lambda) from + lambda to + offset with
    from in box k, to in box k+1, offset in the footprint, and it lies in the obstacle part."""
    w = result["collision"]
    lam, k = w["lambda"], w["piece"]
    assert 0 <= lam <= 1
    assert in_box(w["from"], rs.box_exact(k)) and in_box(w["to"], rs.box_exact(k + 1))
    assert inside_convex(w["offset"], rs.footprint.vertices_exact())
    assert w["point"] == tuple((1 - lam) * f + lam * t + o
                               for f, t, o in zip(w["from"], w["to"], w["offset"]))
    assert inside_convex(w["point"], rs.piece_exact(k))
    assert rs.coordinates(k, *w["point"])["lambda"] == lam
    if w["obstacle"] >= 0:
        assert inside_convex(w["point"], free.part(w["obstacle"], w["part"]))


def test_unsafe_verdict_with_an_exact_collision_witness(tiny):
    free = reach.FreeSpace(tiny)
    # A plan straight down into the pillar [4.5, 7.5] x [-3, -2.2].
    plan = np.column_stack([np.full(6, 6.0), np.linspace(-1.0, -2.0, 6)])
    rs = reach.reachable_set(plan, np.zeros(6), np.full(6, 0.01), tiny.robot["radius"], 0.0)
    r = reach.decide(rs, tiny)
    assert r["verdict"] == "unsafe" and r["collision"] is not None
    assert r["collision"]["obstacle"] == 0 and r["collision"]["part"] == 0
    check_collision(rs, r, free)
    x, y = r["collision"]["point"]
    assert Fraction(4.5) <= x <= Fraction(7.5) and Fraction(-3) <= y <= Fraction(-2.2)
    # Outside the workspace (y = 2 is its top edge): obstacle -1.
    up = reach.reachable_set([[0.0, 1.6], [0.0, 1.9]], [0, 0], [0, 0], 0.25, footprint="square")
    r = reach.decide(up, free)
    assert r["verdict"] == "unsafe" and r["collision"]["obstacle"] == -1
    check_collision(up, r, free)
    # Touching counts: a square footprint whose edge reaches y = -2.2 exactly collides; the disc's
    # polygon reaches 1.0004 r along the axes, so it collides a little earlier.
    touch = np.array([[6.0, -2.2 + 0.25], [6.0, -2.2 + 0.25]])
    assert reach.decide(reach.reachable_set(touch, [0, 0], [0, 0], 0.25, footprint="square"),
                        tiny)["verdict"] == "unsafe"
    beside = np.nextafter(touch, [[0, 1], [0, 1]])   # one double up: strictly clear
    assert reach.decide(reach.reachable_set(beside, [0, 0], [0, 0], 0.25, footprint="square"),
                        tiny)["verdict"] == "safe"
    assert reach.decide(reach.reachable_set(beside, [0, 0], [0, 0], 0.25), tiny)["verdict"] \
        == "unsafe"
    clear = np.array([[6.0, -2.2 + 0.5], [6.0, -2.2 + 0.5]])
    assert reach.decide(reach.reachable_set(clear, [0, 0], [0, 0], 0.25), tiny)["verdict"] \
        == "safe"


def test_bad_reachable_set_input(tiny):
    with pytest.raises(ValueError, match="sigma_a"):
        reach.reachable_set(np.zeros((3, 2)), [0.1] * 2, [0.1] * 3, 0.3)
    with pytest.raises(ValueError, match=r"sigma_a\[0\] must be finite and >= 0"):
        reach.reachable_set(np.zeros((3, 2)), [-0.1] * 3, [0.1] * 3, 0.3)
    with pytest.raises(ValueError, match=r"sigma_b\[1\]"):
        reach.reachable_set(np.zeros((3, 2)), [0.1] * 3, [0.1, np.inf, 0.1], 0.3)
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        reach.reachable_set(np.zeros((3, 4)), [0.1] * 3, [0.1] * 3, 0.3)
    with pytest.raises(ValueError, match="at least 2 rows"):
        reach.reachable_set(np.zeros((1, 2)), [0.1], [0.1], 0.3)
    with pytest.raises(ValueError, match="prediction"):
        reach.reachable_set([[0, 0], [np.nan, 0]], [0.1] * 2, [0.1] * 2, 0.3)
    with pytest.raises(TypeError, match="prediction"):
        reach.reachable_set(np.array([["a", "b"], ["c", "d"]]), [0.1] * 2, [0.1] * 2, 0.3)
    with pytest.raises(ValueError, match="chord_margin"):
        reach.reachable_set(np.zeros((3, 2)), [0.1] * 3, [0.1] * 3, 0.3, "wide")
    with pytest.raises(TypeError, match="chord_margin"):
        reach.reachable_set(np.zeros((3, 2)), [0.1] * 3, [0.1] * 3, 0.3, [1])
    # A chord margin is taken exactly whatever its number type.
    plan2 = np.array([[0.0, 0.0], [1.0, 0.0]])
    margins = [reach.reachable_set(plan2, [0, 0], [0, 0], 0.25, m).footprint.chord_margin
               for m in (Fraction(1, 3), np.int64(2), 2, np.float32(0.5), 0.5, "1/3")]
    assert margins == [Fraction(1, 3), 2, 2, Fraction(1, 2), Fraction(1, 2), Fraction(1, 3)]
    with pytest.raises(TypeError, match="bool"):
        reach.reachable_set(plan2, [0, 0], [0, 0], 0.25, True)
    with pytest.raises(ValueError, match="finite"):
        reach.reachable_set(plan2, [0, 0], [0, 0], 0.25, np.nan)
    with pytest.raises(ValueError, match="frame"):
        reach.reachable_set(np.zeros((3, 2)), [0.1] * 3, [0.1] * 3, 0.3, frame="polar")
    with pytest.raises(ValueError, match="footprint"):
        reach.reachable_set(np.zeros((3, 2)), [0.1] * 3, [0.1] * 3, 0.3, footprint="hexagon")
    with pytest.raises(ValueError, match="pieces"):
        reach.reachable_set(np.zeros((3, 2)), [0.1] * 3, [0.1] * 3, 0.3, pieces=3)
    with pytest.raises(TypeError, match="FreeSpace"):
        reach.decide(reach.reachable_set(np.zeros((3, 2)), [0.1] * 3, [0.1] * 3, 0.3), "map")


def test_decide_releases_the_gil(paper_sim):
    # A long plan with wide tubes across paper_sim's map: many exact tests per call.
    n = 10001
    t = np.linspace(0.0, 1.0, n)
    plan = np.column_stack([1.0 + 8.0 * t, 1.0 + 4.0 * np.sin(12.0 * t)])
    rs = reach.reachable_set(plan, np.full(n, 0.3), np.full(n, 0.3), 0.25, frame="plan-chord")
    free = reach.FreeSpace(paper_sim)
    ticks, seconds = ticks_during(lambda: reach.decide(rs, free, stop_at_first_collision=False))
    # Were the GIL held, this thread could not wake at all during the call (a tick or two around).
    assert seconds > 0.1, "the call is too short to tell"
    assert ticks >= 5, f"{ticks} ticks during a {seconds:.2f} s call"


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


def test_reach_decides_as_the_certifier(certificates, tiny, tiny_model):
    """Each certificate's plan, rebuilt from the model's tube and the failure's footprint in
    Python, gets the certificate's verdict, footprint and separating lines, exactly."""
    out, verdicts = certificates
    free = reach.FreeSpace(tiny)
    for name, verdict in verdicts.items():
        cert = json.loads((out / name).read_text())
        st = cert["statement"]
        plan = np.array([[float(Fraction(x)), float(Fraction(y))] for x, y in cert["prediction"]])
        assert all(Fraction(p) == Fraction(q) for row, exact in zip(plan, cert["prediction"])
                   for p, q in zip(row, exact))
        rs = reach.reachable_set_for(tiny, tiny_model, st["controller"], st["failure"], plan)
        assert rs.footprint.name == cert["footprint"]["shape"]
        assert rs.footprint.vertices_exact() == [(Fraction(x), Fraction(y))
                                                 for x, y in cert["footprint"]["vertices"]]
        r = reach.decide(rs, free, witnesses=True)
        assert r["verdict"] == verdict == cert["verdict"]
        if verdict == "safe":
            assert [(w["piece"], w["obstacle"], w["part"], w["a"], w["b"], w["c"])
                    for w in r["separations"]] == \
                [(w["piece"], w["obstacle"], w["part"], Fraction(w["a"]), Fraction(w["b"]),
                  Fraction(w["c"])) for w in cert["separations"]]
            check_separations(rs, r, free)
        else:
            assert r["collision"]["lambda"] == Fraction(cert["collision"]["lambda"])
            check_collision(rs, r, free)


def test_tampered_and_unreadable_certificates(certificates, tiny, tiny_model, tmp_path):
    out, verdicts = certificates
    name = next(iter(verdicts))
    cert = json.loads((out / name).read_text())
    cert["tube"]["sigma_x"][-1] = "0"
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
