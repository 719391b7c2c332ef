"""dtmr.audit: the report `dtmr audit` writes, for the same model, episodes and seed, as dicts and
as the command line's files."""
import pytest

import dtmr
from conftest import CORRIDOR, run_cli

ARGS = dict(episodes=4, seed=11, threads=2)


@pytest.fixture(scope="module")
def cli_audit(corridor_model_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("audit")
    result = run_cli("audit", "--scenario", CORRIDOR, "--model", corridor_model_dir,
                     "--episodes", ARGS["episodes"], "--seed", ARGS["seed"],
                     "--threads", ARGS["threads"], "--out", out, check=False)
    assert result.returncode in (0, 1), result.stderr
    return out, result.returncode


@pytest.fixture(scope="module")
def report(corridor, corridor_model):
    return dtmr.audit(corridor, corridor_model, **ARGS)


def test_audit_writes_what_the_cli_writes(report, cli_audit, tmp_path):
    out, code = cli_audit
    assert report.csv() == (out / "audit.csv").read_text()
    assert report.sets_csv() == (out / "audit-sets.csv").read_text()
    assert report.markdown() == (out / "audit.md").read_text()
    assert (code == 1) == bool(report.exceeded)
    report.write(tmp_path)
    for f in ("audit.md", "audit.csv", "audit-sets.csv", "audit-sets.svg"):
        assert (tmp_path / f).read_bytes() == (out / f).read_bytes(), f


def test_audit_report_as_dicts(report, corridor, corridor_model):
    d = report.to_dict()
    assert d["episodes"] == report.episodes == ARGS["episodes"]
    assert d["plausible_alpha"] == corridor.recovery["plausible_alpha"]
    # The three estimators the model directory holds, each with its all-pairs rate.
    assert set(d["tube_violations"]) == {"max", "conformal", "joint-conformal"}
    for pairs in d["tube_violations"].values():
        total = pairs[("*", "*")]
        assert total["n"] == sum(r["n"] for p, r in pairs.items() if p != ("*", "*"))
        if total["n"]:
            assert total["lo"] <= total["rate"] == total["k"] / total["n"] <= total["hi"]
    assert set(d["set_misses"]) == {"knn", "boundary"}
    for scheme in ("knn", "boundary"):
        assert len(d["level_coverage"][scheme]) == len(d["levels"]) == len(d["level_size"][scheme])
        for failure, rate in d["set_misses"][scheme].items():
            assert failure in corridor_model.failures and 0 <= rate["k"] <= rate["n"]
    assert d["exceeded"] == report.exceeded


def test_audit_bad_options(corridor, corridor_model):
    with pytest.raises(ValueError, match="episodes"):
        dtmr.audit(corridor, corridor_model, episodes=0)
    with pytest.raises(ValueError, match="policy"):
        dtmr.audit(corridor, corridor_model, episodes=1, policy="none")
    with pytest.raises(ValueError, match="plausible_alpha"):
        dtmr.audit(corridor, corridor_model, episodes=1, plausible_alpha=2.0)
