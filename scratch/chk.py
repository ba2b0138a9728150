import sys, time; sys.path.insert(0,'.'); sys.path.insert(0,'tests')
import shapely, numpy as np
from hexpatch import fake_cover
from coverage_opt import patrol as P
for name, poly in [("Lshape", shapely.Polygon([(0,0),(300,0),(300,100),(100,100),(100,300),(0,300)])),
                   ("tri", shapely.Polygon([(0,0),(900,0),(100,250)]))]:
    cov = fake_cover(poly, 1.0)
    for closed in (False, True):
        t=time.perf_counter(); p = P.plan_patrol(cov, closed=closed); dt=time.perf_counter()-t
        t=time.perf_counter(); pr = P.check_patrol(p); dt2=time.perf_counter()-t
        m=p.metrics(); print(name, closed, m['centers'], m['jumps'], m['reverse_legs'], round(m['length_ratio'],4), round(np.degrees(m['max_heading_offset']),1), f"{dt:.2f}s check {dt2:.2f}s", pr)
