import sys, time, cProfile, pstats; sys.path.insert(0,'.'); sys.path.insert(0,'tests')
import shapely, numpy as np
from hexpatch import fake_cover
from coverage_opt import patrol as P
cov = fake_cover(shapely.Point(0,0).buffer(290, 64), 1.0)
cProfile.run("p = P.plan_patrol(cov)", "scratch/prof.out")
pstats.Stats("scratch/prof.out").sort_stats("tottime").print_stats(12)
