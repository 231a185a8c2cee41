#!/usr/bin/env python3
"""Goal statistics of babble SAGG-RIAC arm run folders (Python 3 stdlib only).

Usage:
  goal-spread.py [--hist DIR] [--tsv FILE] [--detail] LABEL=GLOB [LABEL=GLOB ...]

    python3 goal-spread.py --hist hist 'defaults=runs/def-15/runs/*' 'rest4=runs/rest4-15/runs/*'

Prints one row per condition: the share of own goals inside the reachable
half disc, overall and per mode; over the goals inside, the largest share
of one of 4 equal-area sectors and of 4 equal-area annuli, the shares
within 10 of the rest hand and within 25 of the base; where the
mode-1 goals outside lie; the final test error; and how many seeds meet
share >= 0.7 with no sector and no annulus holding more than half.

Each LABEL=GLOB is one condition; GLOB matches its run folders (one per seed).

"Own goals" follow server/src/run_folder.rs (WriterState::record, GoalChosen):
every goal the strategy chose itself, i.e. every mode except `social` and
`motor` (interest, random, lowest-competence, uniform, island). In goals.csv
the goal itself is the row with an empty `subgoal` cell (sub-goals 1..l-1
precede it). Inside = goal_0 >= 0 and hypot(goal_0, goal_1) <= R (R = the
arm length, 50; run_folder uses config.reach()). summary.json counts also the
one unfinished goal, so its fraction can differ in the 3rd decimal.
"""
import csv, glob, json, math, os, statistics, sys

R = 50.0
SECTORS = [(-90, -45), (-45, 0), (0, 45), (45, 90)]
ANNULI = [0.0, 25.0, 50 * math.sqrt(0.5), 50 * math.sqrt(0.75), 50.0]  # equal-area
OUT_BANDS = [50, 55, 60, 75, 100, 150, 1e9]
OWN = {"interest", "random", "lowest-competence", "uniform", "island"}


def inside(x, y):
    return x >= 0.0 and math.hypot(x, y) <= R


def load_run(d):
    rows = []
    with open(os.path.join(d, "goals.csv")) as f:
        for r in csv.DictReader(f):
            rows.append(r)
    summ = json.load(open(os.path.join(d, "summary.json")))
    regions = {}
    rp = os.path.join(d, "regions.json")
    if os.path.exists(rp):
        for g in json.load(open(rp))["regions"]:
            regions[g["id"]] = g
    return rows, summ, regions


def contains(bounds, p):
    return all(lo <= v <= hi for (lo, hi), v in zip(bounds, p))


def run_stats(d):
    rows, summ, regions = load_run(d)
    # The arm starts at rest: the first attempt's start is the rest hand
    # ((50, 0) for the straight arm, about (31.9, 0) for the 15-DOF half circle).
    REST = (float(rows[0]["start_0"]), float(rows[0]["start_1"]))
    s = {"dir": d, "final_error": summ["final_evaluation"]["mean"],
         "summary_share": summ.get("goals_reachable_fraction")}
    goals = []  # (mode, x, y, goal_start_is_rest, row)
    first_start = None
    for r in rows:
        if first_start is None:
            first_start = (float(r["start_0"]), float(r["start_1"]))
        if r["subgoal"] == "":
            if r["mode"] in OWN:
                gs = first_start
                goals.append((r["mode"], float(r["goal_0"]), float(r["goal_1"]),
                              math.dist(gs, REST) < 1e-6, r))
            first_start = None
    n = len(goals)
    ins = [g for g in goals if inside(g[1], g[2])]
    s["goals"] = n
    s["share"] = len(ins) / n if n else float("nan")
    for m in ["interest", "random", "lowest-competence", "uniform"]:
        gm = [g for g in goals if g[0] == m]
        s["n_" + m] = len(gm)
        s["share_" + m] = (sum(inside(g[1], g[2]) for g in gm) / len(gm)) if gm else float("nan")

    def spread(pts, key):
        k = len(pts)
        if not k:
            for i in range(4):
                s[f"{key}sector{i}"] = s[f"{key}annulus{i}"] = float("nan")
            s[key + "rest10"] = s[key + "base25"] = float("nan")
            return
        angles = [math.degrees(math.atan2(y, x)) for x, y in pts]
        radii = [math.hypot(x, y) for x, y in pts]
        for i, (a0, a1) in enumerate(SECTORS):
            s[f"{key}sector{i}"] = sum(a0 <= a < a1 or (a1 == 90 and a == 90) for a in angles) / k
        for i in range(4):
            r0, r1 = ANNULI[i], ANNULI[i + 1]
            s[f"{key}annulus{i}"] = sum(r0 <= r < r1 or (i == 3 and r == r1) for r in radii) / k
        s[key + "rest10"] = sum(math.dist((x, y), REST) <= 10 for x, y in pts) / k
        s[key + "base25"] = sum(r <= 25 for r in radii) / k
        s[key + "maxsector"] = max(s[f"{key}sector{i}"] for i in range(4))
        s[key + "maxannulus"] = max(s[f"{key}annulus{i}"] for i in range(4))

    spread([(g[1], g[2]) for g in ins], "")
    spread([(g[1], g[2]) for g in ins if g[0] == "interest"], "m1_")
    # where mode-1 goals outside lie: radius bands
    out1 = [math.hypot(g[1], g[2]) for g in goals if g[0] == "interest" and not inside(g[1], g[2])]
    n1 = s["n_interest"] or 1
    for a, b in zip(OUT_BANDS, OUT_BANDS[1:]):
        s[f"m1out_{a}"] = sum(a < r <= b for r in out1) / n1  # share of ALL mode-1 goals
    # rest hand: goals whose path starts at the rest hand, attempts starting at it
    s["goal_from_rest"] = sum(g[3] for g in goals) / n if n else float("nan")
    s["attempt_from_rest"] = sum(math.dist((float(r["start_0"]), float(r["start_1"])), REST) < 1e-6 for r in rows) / len(rows)
    # the leaf holding the rest hand: share of mode-1 goals drawn in it, its area, its interest
    rest_leaf_rows = []
    all_int = []
    m1_in_rest_leaf = 0
    m1_total = 0
    areas = []
    for r in rows:
        reg = regions.get(int(r["region"])) if r["region"] != "" else None
        if reg is None:
            continue
        inrest = contains(reg["bounds"], REST)
        if r["interest"] != "":
            all_int.append(float(r["interest"]))
            if inrest:
                rest_leaf_rows.append((int(r["step"]), float(r["interest"])))
        if r["subgoal"] == "" and r["mode"] == "interest":
            m1_total += 1
            if inrest:
                m1_in_rest_leaf += 1
                (x0, x1), (y0, y1) = reg["bounds"]
                areas.append((x1 - x0) * (y1 - y0))
    s["m1_in_rest_leaf"] = m1_in_rest_leaf / m1_total if m1_total else float("nan")
    s["rest_leaf_area"] = statistics.median(areas) if areas else float("nan")
    steps = summ["steps"]
    for q in range(4):
        lo, hi = q * steps / 4, (q + 1) * steps / 4
        v = [i for st, i in rest_leaf_rows if lo < st <= hi]
        s[f"rest_leaf_interest_q{q}"] = statistics.mean(v) if v else float("nan")
    s["attempts_goal_rest10"] = sum(math.dist((float(r["goal_0"]), float(r["goal_1"])), REST) <= 10 for r in rows) / len(rows)
    for q in range(4):
        lo, hi = q * steps / 4, (q + 1) * steps / 4
        m1q = [g for g in goals if g[0] == "interest" and lo < int(g[4]["step"]) <= hi]
        s[f"m1_rest10_q{q}"] = sum(math.dist((g[1], g[2]), REST) <= 10 for g in m1q) / len(m1q) if m1q else float("nan")
        s[f"m1_share_q{q}"] = sum(inside(g[1], g[2]) for g in m1q) / len(m1q) if m1q else float("nan")
    s["all_interest_mean"] = statistics.mean(all_int) if all_int else float("nan")
    # final tree: leaf interest rank of the leaf holding the rest hand
    leaves = [g for g in regions.values() if not g["children"]]
    if leaves:
        mn = min(g["interest"] for g in leaves)
        tot = sum(g["interest"] - mn for g in leaves)
        rl = [g for g in leaves if contains(g["bounds"], REST)]
        s["final_rest_leaf_p"] = sum(g["interest"] - mn for g in rl) / tot if tot > 0 else float("nan")
        s["final_leaves"] = len(leaves)
        # leaves' interest mass inside/straddling the disc
        def cls(g):
            (x0, x1), (y0, y1) = g["bounds"]
            # nearest and farthest point of the box to the origin
            nx = min(max(0, x0), x1); ny = min(max(0, y0), y1)
            fx = max(abs(x0), abs(x1)); fy = max(abs(y0), abs(y1))
            if math.hypot(nx, ny) > R:
                return "out"
            if math.hypot(fx, fy) <= R:
                return "in"
            return "edge"
        def near_rest(g):
            (x0, x1), (y0, y1) = g["bounds"]
            return math.dist(((x0 + x1) / 2, (y0 + y1) / 2), REST) <= 10
        nr = [g for g in leaves if near_rest(g)]
        s["final_leaves_rest10"] = len(nr)
        s["final_area_rest10"] = sum((g["bounds"][0][1] - g["bounds"][0][0]) * (g["bounds"][1][1] - g["bounds"][1][0]) for g in nr)
        s["final_p_rest10"] = sum(g["interest"] - mn for g in nr) / tot if tot > 0 else float("nan")
        s["final_meaninterest_rest10"] = statistics.mean(g["interest"] for g in nr) if nr else float("nan")
        s["final_meaninterest_all"] = statistics.mean(g["interest"] for g in leaves)
        for c in ["in", "edge", "out"]:
            s["final_p_" + c] = sum(g["interest"] - mn for g in leaves if cls(g) == c) / tot if tot > 0 else float("nan")
    s["m1out_band"] = s["m1out_50"]
    s["m1out_beyond55"] = sum(s[f"m1out_{a}"] for a in OUT_BANDS[1:-1])
    s["_pts_in"] = [(g[1], g[2]) for g in ins]
    s["_pts_m1"] = [(g[1], g[2]) for g in goals if g[0] == "interest"]
    return s


def hist(pts, nx=10, ny=20):
    grid = [[0] * nx for _ in range(ny)]
    for x, y in pts:
        if 0 <= x <= 50 and -50 <= y <= 50:
            i = min(int(x / 5), nx - 1)
            j = min(int((y + 50) / 5), ny - 1)
            grid[j][i] += 1
    lines = ["      x: " + "".join(f"{5*i:>5}" for i in range(nx)) + "   (cells 5x5; counts pooled over seeds)"]
    for j in reversed(range(ny)):
        y0 = -50 + 5 * j
        lines.append(f"y {y0:>4}..{y0+5:<4}" + "".join(f"{grid[j][i]:>5}" for i in range(nx)))
    return "\n".join(lines)


def ms(vals):
    v = [x for x in vals if not (isinstance(x, float) and math.isnan(x))]
    if not v:
        return "nan"
    if len(v) == 1:
        return f"{v[0]:.3f}"
    return f"{statistics.mean(v):.3f} ± {statistics.stdev(v):.3f}"


def mean(vals):
    v = [x for x in vals if not math.isnan(x)]
    return statistics.mean(v) if v else float("nan")


def main(argv):
    histdir = None
    tsv = None
    detail = False
    conds = []
    it = iter(argv)
    for a in it:
        if a == "--hist":
            histdir = next(it)
        elif a == "--tsv":
            tsv = next(it)
        elif a == "--detail":
            detail = True
        else:
            label, pat = a.split("=", 1)
            conds.append((label, sorted(d for d in glob.glob(pat) if os.path.exists(os.path.join(d, "summary.json")))))
    cols = ["share", "share_interest", "share_random", "share_lowest-competence", "maxsector", "maxannulus",
            "rest10", "base25", "m1out_band", "m1out_beyond55", "final_error"]
    out = []
    hdr = "condition\tseeds\t" + "\t".join(cols) + "\tseeds_ok"
    print(hdr)
    for label, dirs in conds:
        st = [run_stats(d) for d in dirs]
        if not st:
            print(label, "no runs", file=sys.stderr)
            continue
        ok = sum(s["share"] >= 0.7 and s["maxsector"] <= 0.5 and s["maxannulus"] <= 0.5 for s in st)
        line = f"{label}\t{len(st)}\t" + "\t".join(
            (ms([s[c] for s in st]) if c in ("final_error", "share") else f"{mean([s[c] for s in st]):.3f}") for c in cols) + f"\t{ok}"
        print(line)
        out.append(line)
        if detail:
            keys = [k for k in st[0] if not k.startswith("_") and k != "dir"]
            for k in keys:
                print(f"   {k:28s} mean={mean([float(s.get(k, float('nan'))) for s in st]):.4f}  per seed: " +
                      " ".join(f"{float(s.get(k, float('nan'))):.3f}" for s in st))
        if histdir:
            os.makedirs(histdir, exist_ok=True)
            with open(os.path.join(histdir, label + ".txt"), "w") as f:
                pin = [p for s in st for p in s["_pts_in"]]
                pm1 = [p for s in st for p in s["_pts_m1"]]
                f.write(f"{label}: {len(st)} runs: {', '.join(dirs)}\n\n")
                f.write(f"Own goals inside the half disc (all modes), n = {len(pin)}\n")
                f.write(hist(pin) + "\n\n")
                f.write(f"Mode-1 (interest) goals in the box [0,50]x[-50,50] (inside or not; corners lie outside the disc), n in box = "
                        f"{sum(1 for x, y in pm1 if 0 <= x <= 50 and -50 <= y <= 50)} of {len(pm1)} mode-1 goals\n")
                f.write(hist(pm1) + "\n\n")
                f.write("Per seed:\n")
                for s in st:
                    f.write(f"  {s['dir']}: share {s['share']:.3f} (summary {s['summary_share']:.3f}), mode1 {s['share_interest']:.3f}, "
                            f"sectors " + " ".join(f"{s[f'sector{i}']:.2f}" for i in range(4)) +
                            ", annuli " + " ".join(f"{s[f'annulus{i}']:.2f}" for i in range(4)) +
                            f", rest10 {s['rest10']:.2f}, base25 {s['base25']:.2f}, err {s['final_error']:.2f}\n")
    if tsv:
        with open(tsv, "a") as f:
            for line in out:
                f.write(line + "\n")


if __name__ == "__main__":
    main(sys.argv[1:])
