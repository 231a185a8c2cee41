#!/usr/bin/env python3
"""Where in the reachable half disc an arm run's final test error lies.

usage:
  zones.py [--band] LABEL=GLOB [LABEL=GLOB ...]
  python3 zones.py 'sagg-riac=runs/arm-3dof/runs/arm15-sagg-riac-*' \
                   'sagg-random=runs/arm-3dof/runs/arm15-sagg-random-*'

Each GLOB names run folders (`babble run` or `babble compare` output). The
half disc of radius 50 is cut into three zones: the base (radius < 20), the
wall (radius >= 20, more than 60 degrees from the x axis) and the middle
(the rest). With --band it is cut into four instead: the band along the
wall (x < 15, whatever the radius), then of the rest the base (radius <
25), the edge (radius > 45) and the middle. For each label it prints, over
its runs, the mean final error of the test goals in each zone (`evaluation-goals.csv`, the last evaluation),
how much of the mean test error each zone makes, and the share of the
run's attempts (goals and sub-goals, `goals.csv`) that ended in each zone.
Standard library only.
"""

import csv
import glob
import math
import statistics
import sys

ZONES = ("base", "wall", "middle")
BANDS = ("band", "base", "edge", "middle")


def radius(x, y):
    """The distance of (x, y) from the base, or None outside the half disc."""
    r = math.hypot(x, y)
    return None if r > 50 or x < 0 else r


def zone(x, y):
    """The zone of (x, y), or None outside the half disc."""
    r = radius(x, y)
    if r is None:
        return None
    if r < 20:
        return "base"
    return "wall" if abs(math.degrees(math.atan2(y, x))) > 60 else "middle"


def band(x, y):
    """The zone of (x, y) with --band, or None outside the half disc."""
    r = radius(x, y)
    if r is None:
        return None
    if x < 15:
        return "band"
    return "base" if r < 25 else "edge" if r > 45 else "middle"


def run_zones(folder, zone, zones):
    """(errors by zone, goal count, attempt shares by zone) of one run."""
    with open(f"{folder}/evaluation-goals.csv") as f:
        rows = list(csv.DictReader(f))
    last = max(int(r["step"]) for r in rows)
    errors = {z: [] for z in zones}
    goals = 0
    for r in rows:
        if int(r["step"]) != last:
            continue
        goals += 1
        z = zone(float(r["goal_0"]), float(r["goal_1"]))
        if z:
            errors[z].append(float(r["error"]))
    with open(f"{folder}/goals.csv") as f:
        ends = [zone(float(r["reached_0"]), float(r["reached_1"])) for r in csv.DictReader(f)]
    shares = {z: ends.count(z) / max(len(ends), 1) for z in zones}
    return errors, goals, shares


def main(args):
    split, zones = (band, BANDS) if args[:1] == ["--band"] else (zone, ZONES)
    args = args[1:] if split is band else args
    if not args or any("=" not in a for a in args):
        sys.exit(__doc__)
    print("| runs | zone | test goals per run | mean error there | part of the mean test error | attempts ending there |")
    print("|---|---|---|---|---|---|")
    for arg in args:
        label, pattern = arg.split("=", 1)
        folders = sorted(glob.glob(pattern))
        if not folders:
            sys.exit(f"{label}: no run folder matches {pattern}")
        runs = [run_zones(f, split, zones) for f in folders]
        for z in zones:
            errs = [e for errors, _, _ in runs for e in errors[z]]
            per_run = len(errs) / len(runs)
            part = statistics.mean(sum(errors[z]) / goals for errors, goals, _ in runs)
            share = statistics.mean(s[z] for _, _, s in runs)
            mean = statistics.mean(errs) if errs else float("nan")
            print(f"| {label} ({len(runs)}) | {z} | {per_run:.0f} | {mean:.2f} | {part:.2f} | {share:.3f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
