"""The teacher experiments of docs/results/social.md, from their run folders.

    python3 teacher.py RUNS [CONDITION ...]

RUNS holds one `babble compare` output folder per condition (the first
condition named, `none` by default, is the baseline). Prints, per DOF and
condition: the final mean error (median and IQR over seeds), a two-sided
Mann-Whitney p against the baseline, the demonstrations and the steps they
took (summary.json), and the area covered: the share of the reachable half
disc's 2 x 2 cells (x >= 0, radius <= 50) holding a point the hand reached
in some attempt (goals.csv, sub-goals included). Then the median error at
each evaluation, per condition. Standard library only.
"""
import csv, glob, json, math, os, statistics as st, sys

base = sys.argv[1]
conds = sys.argv[2:] or sorted(os.listdir(base), key=lambda c: (c != "none", c))


def mw(a, b):
    # Two-sided Mann-Whitney U, normal approximation (ties get mean ranks).
    allv = sorted([(v, 0) for v in a] + [(v, 1) for v in b])
    ranks, i = [0.0] * len(allv), 0
    while i < len(allv):
        j = i
        while j + 1 < len(allv) and allv[j + 1][0] == allv[i][0]:
            j += 1
        for k in range(i, j + 1):
            ranks[k] = (i + j) / 2 + 1
        i = j + 1
    n1, n2 = len(a), len(b)
    u = sum(r for r, (_, g) in zip(ranks, allv) if g == 0) - n1 * (n1 + 1) / 2
    sd = math.sqrt(n1 * n2 * (n1 + n2 + 1) / 12)
    return math.erfc(abs((u - n1 * n2 / 2) / sd) / math.sqrt(2)) if sd else 1.0


def quartiles(v):
    v = sorted(v)
    at = lambda p: v[min(len(v) - 1, int(p * (len(v) - 1) + 0.5))]
    return st.median(v), at(0.25), at(0.75)


CELL, REACH = 2.0, 50.0
cells = {(i, j) for i in range(int(REACH / CELL)) for j in range(-int(REACH / CELL), int(REACH / CELL))
         if math.hypot((i + 0.5) * CELL, (j + 0.5) * CELL) <= REACH}


def covered(path):
    seen = set()
    for r in csv.DictReader(open(path)):
        x, y = float(r["reached_0"]), float(r["reached_1"])
        c = (math.floor(x / CELL), math.floor(y / CELL))
        if c in cells:
            seen.add(c)
    return len(seen) / len(cells)


runs = {}
for cond in conds:
    for d in glob.glob(f"{base}/{cond}/runs/*"):
        s = json.load(open(f"{d}/summary.json"))
        curve = [(int(r["step"]), float(r["mean_error"])) for r in csv.DictReader(open(f"{d}/evaluation.csv"))]
        runs.setdefault((s["dofs"], cond), []).append(dict(
            error=s["final_evaluation"]["mean"], demos=s["demonstrations"], demo_steps=s["demonstration_steps"],
            area=covered(f"{d}/goals.csv"), curve=curve))

print("| DOF | condition | seeds | final mean error, median (IQR) | p vs " + conds[0] + " | demonstrations | their steps | area covered |")
print("|---|---|---|---|---|---|---|---|")
for dofs in sorted({k[0] for k in runs}):
    for cond in conds:
        v = runs.get((dofs, cond), [])
        if not v:
            continue
        m, a, b = quartiles([x["error"] for x in v])
        p = "—" if cond == conds[0] else f"{mw([x['error'] for x in v], [x['error'] for x in runs[(dofs, conds[0])]]):.2g}"
        print(f"| {dofs} | {cond} | {len(v)} | {m:.3f} ({a:.3f}–{b:.3f}) | {p} | {st.median([x['demos'] for x in v]):.0f} | "
              f"{st.median([x['demo_steps'] for x in v]):.0f} | {st.median([x['area'] for x in v]):.3f} |")
print()
for dofs in sorted({k[0] for k in runs}):
    steps = [s for s, _ in runs[(dofs, conds[0])][0]["curve"]]
    print(f"| {dofs} DOF, step | " + " | ".join(f"{s:,}" for s in steps) + " |")
    print("|---|" + "---|" * len(steps))
    for cond in conds:
        v = runs.get((dofs, cond), [])
        if v:
            print(f"| {cond} | " + " | ".join(f"{st.median([x['curve'][i][1] for x in v]):.2f}" for i in range(len(steps))) + " |")
    print()
