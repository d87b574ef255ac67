#!/usr/bin/python3
"""scripts/benchmarks judges what it is given: a benchmark whose values are all
"reported only" fails (it checks nothing), one asserted value within its tolerance
passes, one outside fails, and an unconverged run fails.
Usage: check_benchmark_runner.py SOURCE_ROOT
"""
import importlib.machinery
import importlib.util
import sys

loader = importlib.machinery.SourceFileLoader("benchmarks", f"{sys.argv[1]}/scripts/benchmarks")
spec = importlib.util.spec_from_loader("benchmarks", loader)
runner = importlib.util.module_from_spec(spec)
loader.exec_module(runner)


def summary(value, converged=True):
    return {"reference_tolerance": 1e-3, "iteration": {"converged": converged},
            "probes": [{"point": [0.5], "incident_radiation": value, "reference": 1.0}], "averages": []}


def bench(asserted):
    return {"name": "fake", "tolerance": 0.01, "asserted": lambda item: asserted}


cases = [("asserts nothing", bench(False), summary(1.0), True),
         ("within tolerance", bench(True), summary(1.005), False),
         ("outside tolerance", bench(True), summary(1.02), True),
         ("not converged", bench(True), summary(1.0, converged=False), True)]
failures = 0
for label, b, s, should_fail in cases:
    _, failed = runner.compare(b, s)
    ok = failed == should_fail
    failures += not ok
    print(f"{'ok  ' if ok else 'FAIL'} {label}: failed = {failed}")
sys.exit(1 if failures else 0)
