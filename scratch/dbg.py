import sys; sys.path.insert(0,'.'); sys.path.insert(0,'tests')
import shapely, numpy as np
from hexpatch import fake_cover
from coverage_opt import patrol as P
cov = fake_cover(shapely.box(0,0,20,20), 1.0)
p = P.plan_patrol(cov, mode="paper")
c = cov.centers; bd = cov.region.distance_to_boundary(c)
un = sorted(set(range(len(c))) - set(p.order.tolist()))
print("unvisited", [(c[i].round(2).tolist(), cov.lattice[i].tolist(), round(float(bd[i]),3)) for i in un])
for i in p.route[:60]:
    pass
r = p.route.tolist()
for j,i in enumerate(r):
    if c[i][0] > 18 and c[i][1] > 16: print(j, c[i].round(2), cov.lattice[i], round(float(bd[i]),3))
