"""The island experiment of docs/results/social.md, from its run folders.

    python3 islands.py RUNS [RADIUS]

RUNS holds one `babble compare` output folder per condition (none, goal,
island). Prints, per strategy and condition, the final error on the test
goals within RADIUS (15) of the island's point, the final mean error on all
test goals, two-sided Mann-Whitney p-values (normal approximation), the
goals each run chose near the point and those drawn in the island; then the
median error near the point at every other evaluation. Standard library
only.
"""
import csv, math, glob, json, sys, statistics as st

P = (45.0, -18.0)
R = float(sys.argv[2]) if len(sys.argv) > 2 else 15.0
base = sys.argv[1] if len(sys.argv) > 1 else "runs"
def mw(a,b):
    # two-sided Mann-Whitney U, normal approximation with tie correction
    allv=sorted([(v,0) for v in a]+[(v,1) for v in b])
    ranks=[0]*len(allv); i=0
    while i<len(allv):
        j=i
        while j+1<len(allv) and allv[j+1][0]==allv[i][0]: j+=1
        for k in range(i,j+1): ranks[k]=(i+j)/2+1
        i=j+1
    r1=sum(r for r,(v,g) in zip(ranks,allv) if g==0)
    n1,n2=len(a),len(b); u=r1-n1*(n1+1)/2
    mu=n1*n2/2; sd=math.sqrt(n1*n2*(n1+n2+1)/12)
    z=(u-mu)/sd if sd else 0
    return math.erfc(abs(z)/math.sqrt(2))
def q(v):
    v=sorted(v); n=len(v)
    f=lambda p: v[min(n-1,int(p*(n-1)+0.5))]
    return st.median(v), f(0.25), f(0.75)
res={}
for cond in ['none','goal','island']:
    for d in sorted(glob.glob(f'{base}/{cond}/runs/*')):
        strat='sagg-riac' if 'sagg-riac' in d else 'sagg-random'
        rows=list(csv.DictReader(open(d+'/evaluation-goals.csv')))
        steps=sorted({int(r['step']) for r in rows})
        near=lambda r: math.hypot(float(r['goal_0'])-P[0],float(r['goal_1'])-P[1])<=R
        curve=[]
        for s in steps:
            e=[float(r['error']) for r in rows if int(r['step'])==s and near(r)]
            curve.append(sum(e)/len(e))
        last=[float(r['error']) for r in rows if int(r['step'])==steps[-1]]
        sm=json.load(open(d+'/summary.json'))
        g=list(csv.DictReader(open(d+'/goals.csv')))
        own_near=sum(1 for r in g if not r['subgoal'] and r['mode']!='social' and math.hypot(float(r['goal_0'])-P[0],float(r['goal_1'])-P[1])<=R)
        res.setdefault((strat,cond),[]).append(dict(near=curve[-1], curve=curve, steps=steps, all=sum(last)/len(last), island_goals=sm.get('island_goals',0), own_near=own_near))
ntest=None
rows=list(csv.DictReader(open(glob.glob(f'{base}/none/runs/*')[0]+'/evaluation-goals.csv')))
ntest=sum(1 for r in rows if int(r['step'])==0 and math.hypot(float(r['goal_0'])-P[0],float(r['goal_1'])-P[1])<=R)
print(f"test goals within {R} of {P}: {ntest}")
print("| strategy | condition | median error near the point | IQR | p vs none | p vs goal | median final mean error (all 100) | p vs none | own goals within the radius | island goals |")
print("|---|---|---|---|---|---|---|---|---|---|")
for strat in ['sagg-riac','sagg-random']:
    for cond in ['none','goal','island']:
        v=res[(strat,cond)]
        near=[x['near'] for x in v]; al=[x['all'] for x in v]
        m,a,b=q(near)
        pn='—' if cond=='none' else f"{mw(near,[x['near'] for x in res[(strat,'none')]]):.2g}"
        pg='—' if cond!='island' else f"{mw(near,[x['near'] for x in res[(strat,'goal')]]):.2g}"
        pa='—' if cond=='none' else f"{mw(al,[x['all'] for x in res[(strat,'none')]]):.2g}"
        print(f"| {strat} | {cond} | {m:.3f} | {a:.3f}–{b:.3f} | {pn} | {pg} | {st.median(al):.3f} | {pa} | {st.median([x['own_near'] for x in v]):.0f} | {st.median([x['island_goals'] for x in v]):.0f} |")
# curves: median near-error by step
print()
for strat in ['sagg-riac','sagg-random']:
    steps=res[(strat,'none')][0]['steps']
    print(strat, 'step', ' '.join(str(s) for s in steps[::2]))
    for cond in ['none','goal','island']:
        med=[st.median([x['curve'][i] for x in res[(strat,cond)]]) for i in range(len(steps))]
        print(' ',cond, ' '.join(f"{v:.2f}" for v in med[::2]))
