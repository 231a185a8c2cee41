"""The stage E measurement of docs/mcsagg.md ("Samples per impulse").

Runs, from the repository root, with docs/mcsagg/impulse-samples.patch
applied (it adds `reaching.samples`; with "micro-action" the patched engine
is the engine, run for run):

    for v in micro-action impulse; do for q in 5 0; do for s in $(seq 1 30); do
      babble run --preset arm3-mcsagg --seed $s --set reaching.samples=$v \
        --set maturation.period.quantum=$q --out runs/stage-e/$v-q$q-s$s -q
    done; done; done

then `python3 docs/mcsagg/stage-e.py runs/stage-e` prints, per variant: mean
competence over the 600 steps before and after ψ first reaches 5, the seeds
where it is lower after, the median steps ψ takes from 2.5 to 3 and from 5
to 5.5, and the final test error (needs scipy).
"""
import csv
import statistics as st
import sys

from scipy.stats import mannwhitneyu

root = sys.argv[1] if len(sys.argv) > 1 else "runs/stage-e"
seeds = range(1, 31)


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def first(clock, level):
    return next((int(r["step"]) for r in clock if float(r["psi"]) >= level), None)


def rise(clock, level):
    a, b = first(clock, level), first(clock, level + 0.5)
    return None if a is None or b is None else b - a


rises = {}
for samples in ["micro-action", "impulse"]:
    for q in ["5", "0"]:
        before, after, lower, final = [], [], 0, []
        for s in seeds:
            run = f"{root}/{samples}-q{q}-s{s}"
            clock = rows(f"{run}/maturation.csv")
            t5 = first(clock, 5)
            goals = [(int(r["step"]), float(r["competence"])) for r in rows(f"{run}/goals.csv")]
            b = [c for t, c in goals if t5 is not None and t5 - 600 <= t < t5]
            a = [c for t, c in goals if t5 is not None and t5 <= t < t5 + 600]
            if a and b:
                before.append(st.mean(b))
                after.append(st.mean(a))
                lower += st.mean(a) < st.mean(b)
            final.append(float(rows(f"{run}/evaluation.csv")[-1]["mean_error"]))
            for level in (2.5, 5.0):
                r = rise(clock, level)
                if r is not None:
                    rises.setdefault((samples, q, level), []).append(r)
        print(
            f"{samples:12} quantum {q}: γ {st.mean(before):.3f} → {st.mean(after):.3f}, lower after on {lower}/{len(before)};"
            f" ψ 2.5→3 {st.median(rises[(samples, q, 2.5)]):.0f} steps, 5→5.5 {st.median(rises[(samples, q, 5.0)]):.0f};"
            f" final error {st.mean(final):.2f} ± {st.stdev(final):.2f}"
        )
for samples in ["micro-action", "impulse"]:
    for level in (2.5, 5.0):
        p = mannwhitneyu(rises[(samples, "5", level)], rises[(samples, "0", level)]).pvalue
        print(f"{samples}: ψ {level}→{level + 0.5}, jump at 5 against continuous: Mann-Whitney p = {p:.2f}")
