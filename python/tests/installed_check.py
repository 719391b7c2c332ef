"""Run by run_installed.cmake: the installed package imports from SITE (not the build tree) and
simulates. Usage: python3 installed_check.py SCENARIO SITE"""
import sys

import dtmr
import dtmr._sklearn_export  # noqa: F401  (installed with the package)

scenario, site = sys.argv[1], sys.argv[2]
assert dtmr.__file__.startswith(site), dtmr.__file__
episode = dtmr.simulate(dtmr.Scenario.load(scenario), duration=1.0)
print(dtmr.__version__, episode.trajectory.shape)
