"""Per-evaluation statistics of a McSAGG-RIAC comparison (docs/results/mcsagg.md).

    babble compare --strategies mcsagg-riac,sagg-riac,mcsagg-goal --dofs 15 \
      --seeds 15 --first-seed 31 --steps 200000 --out runs/mc31
    python3 docs/results/mcsagg/curve-stats.py runs/mc31

prints, at each evaluation, the mean ± sd test error of each strategy, the
Welch p of each McSAGG variant against SAGG-RIAC and the seeds where it is
lower; then, per variant, the mean over the curve, the seeds where it is
lower, a sign test and a paired t-test (needs scipy).
"""
import csv, statistics as st, sys, glob, os
from scipy.stats import ttest_ind, ttest_rel, binomtest
root = sys.argv[1]
def curve(strategy, seed):
    d = glob.glob(f'{root}/runs/*{strategy}*s{seed}')
    d = [x for x in d if os.path.basename(x).startswith(f'arm15-{strategy}-')]
    r = list(csv.DictReader(open(f'{d[0]}/evaluation.csv')))
    return {int(x['step']): float(x['mean_error']) for x in r if int(x['step']) > 0}
seeds = sorted({int(r['seed']) for r in csv.DictReader(open(f'{root}/runs.csv'))})
# The McSAGG variants the comparison ran (mcsagg-goal may be left out).
ran = {r['strategy'] for r in csv.DictReader(open(f'{root}/runs.csv'))}
variants = [v for v in ['mcsagg-riac', 'mcsagg-goal'] if v in ran]
C = {s: {seed: curve(s, seed) for seed in seeds} for s in variants + ['sagg-riac']}
steps = sorted(C['sagg-riac'][seeds[0]])
print(' | '.join(['step'] + variants + ['sagg-riac'] + [f'{c} {v}' for v in variants for c in ('p', 'lower')]))
for t in steps:
    err = {v: [C[v][s][t] for s in seeds] for v in C}
    cells = [f"{st.mean(err[v]):.2f} ± {st.stdev(err[v]):.2f}" for v in variants + ['sagg-riac']]
    b = err['sagg-riac']
    for v in variants:
        cells += [f"{ttest_ind(err[v], b, equal_var=False).pvalue:.3f}", f"{sum(x < y for x, y in zip(err[v], b))}/{len(seeds)}"]
    print(' | '.join([str(t)] + cells))
for v in variants:
    m = [st.mean(C[v][s].values()) for s in seeds]; b = [st.mean(C['sagg-riac'][s].values()) for s in seeds]
    lower = sum(x < y for x, y in zip(m, b))
    print(f"{v}: mean over the curve {st.mean(m):.2f} vs {st.mean(b):.2f}; lower on {lower}/{len(seeds)} (sign p {binomtest(lower, len(seeds)).pvalue:.4f}); paired t p {ttest_rel(m, b).pvalue:.4f}")
