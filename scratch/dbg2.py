import sys, time; sys.path.insert(0,'.'); sys.path.insert(0,'tests')
import shapely, numpy as np
from hexpatch import fake_cover
from coverage_opt import patrol as P
cov = fake_cover(shapely.Polygon([(0,0),(900,0),(100,250)]), 1.0)
orig_ns = P._node_search; orig_ss = P._state_search
def ns(*a, **k):
    r = orig_ns(*a, **k); 
    if k.get('banned') is not None or a[3] is None: print("node_search ret", None if r is None else (len(r[0]), r[1]), "banned", k.get('banned'))
    return r
def ss(*a, **k):
    print("state search from", a[1]); return orig_ss(*a, **k)
P._node_search = ns; P._state_search = ss
p = P.plan_patrol(cov, closed=True)
s = p.route[0]; print("start", s, cov.centers[s], "deg", cov.lattice[s])
g = P.lattice_neighbours(cov.lattice, cov.centers, 1.0)
print("start nbrs", g.indices[g.indptr[s]:g.indptr[s+1]], "first leg to", p.route[1])
print(p.gears[-10:], p.route[-10:])
