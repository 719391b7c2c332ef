"""Run by run_installed.cmake: the installed package imports from SITE (not the build tree),
simulates and decides an exact reachable set. Usage: python3 installed_check.py SCENARIO SITE"""
import sys

import dtmr
import dtmr._sklearn_export  # noqa: F401  (installed with the package)

scenario, site = sys.argv[1], sys.argv[2]
assert dtmr.__file__.startswith(site), dtmr.__file__
scenario = dtmr.Scenario.load(scenario)
episode = dtmr.simulate(scenario, duration=1.0)
plan = episode.plans[0, :episode.plan_lengths[0]]
sigma = [0.01] * len(plan)
result = dtmr.reach.decide(dtmr.reach.reachable_set(plan, sigma, sigma, 0.3), scenario)
assert result["verdict"] in ("safe", "unsafe"), result
print(dtmr.__version__, episode.trajectory.shape)
