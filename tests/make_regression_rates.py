#!/usr/bin/env python3
"""Writes tests/regression_rates.inc from an evaluation campaign's summary.json.

The catch-rate regression test (test_regression.cpp) holds each suite x controller of a fixed
subset to a threshold derived from the full campaign's rate; this turns the campaign's
summary.json (written by `limbwave bench`) into the table it includes: caught of the cell's
trials, per suite and controller, sorted. The python@intercept row is left out: the python plugin
is optional.

    tests/make_regression_rates.py [benchmarks/results/eval-seed1/summary.json] [tests/regression_rates.inc]
"""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SKIP = {"python@intercept"}


def main(argv):
    src = argv[1] if len(argv) > 1 else os.path.join(HERE, "..", "benchmarks", "results", "eval-seed1", "summary.json")
    dst = argv[2] if len(argv) > 2 else os.path.join(HERE, "regression_rates.inc")
    try:
        with open(src) as f:
            summary = json.load(f)
        groups = summary["groups"]
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"make_regression_rates: {src}: expected a limbwave campaign summary.json with 'groups': {e}")
    trials = {g["trials"] for g in groups}
    if len(trials) != 1:
        sys.exit(f"make_regression_rates: {src}: expected the same number of trials in every cell, got {sorted(trials)}")
    rows = sorted((g["suite"], g["controller"], g["outcomes"]["caught"]) for g in groups if g["controller"] not in SKIP)
    rel = os.path.relpath(os.path.abspath(src), os.path.join(HERE, ".."))
    lines = [f"// Generated from {rel}: caught of {trials.pop()} per suite × controller."]
    lines += ['    {"%s", "%s", %d},' % r for r in rows]
    with open(dst + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(dst + ".tmp", dst)
    print(f"make_regression_rates: {len(rows)} cells -> {dst}")


if __name__ == "__main__":
    main(sys.argv)
