import sys, time, cProfile, pstats; sys.path.insert(0,'.'); sys.path.insert(0,'tests')
import shapely, numpy as np
from hexpatch import fake_cover
from coverage_opt import patrol as P
cov = fake_cover(shapely.box(0,0,510,510), 1.0)
orig = P._search
calls=[]
def wrapped(*a, **k):
    t=time.perf_counter(); r=orig(*a, **k); calls.append((time.perf_counter()-t, len(r) if r else None)); return r
P._search = wrapped
cProfile.run("p = P.plan_patrol(cov)", "scratch/prof.out")
print(calls)
pstats.Stats("scratch/prof.out").sort_stats("cumtime").print_stats(12)
