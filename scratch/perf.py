import sys, time; sys.path.insert(0,'.'); sys.path.insert(0,'tests')
import shapely, numpy as np
from hexpatch import fake_cover
from coverage_opt import patrol as P
for name, poly in [("square", shapely.box(0,0,510,510)), ("disk", shapely.Point(0,0).buffer(290, 64)),
                   ("Lshape", shapely.Polygon([(0,0),(700,0),(700,250),(250,250),(250,700),(0,700)])),
                   ("tri", shapely.Polygon([(0,0),(900,0),(100,250)]))]:
    cov = fake_cover(poly, 1.0)
    t0=time.perf_counter(); bd = cov.region.distance_to_boundary(cov.centers); t1=time.perf_counter()
    g = P.lattice_neighbours(cov.lattice, cov.centers, 1.0); t2=time.perf_counter()
    p = P.plan_patrol(cov); t3=time.perf_counter()
    m=p.metrics()
    print(name, len(cov.centers), f"bd {t1-t0:.2f}s nbr {t2-t1:.2f}s plan {t3-t2:.2f}s", m['jumps'], round(m['length_ratio'],4), m['reverse_legs'])
