import sys, time; sys.path.insert(0,'.'); sys.path.insert(0,'tests')
import shapely, numpy as np
from hexpatch import fake_cover
from coverage_opt.patrol import plan_patrol, check_patrol
regions = {
 "square": shapely.box(0,0,20,20),
 "hexagon": shapely.Polygon([(10*np.cos(a),10*np.sin(a)) for a in np.linspace(0,2*np.pi,7)[:-1]]),
 "triangle": shapely.Polygon([(0,0),(30,0),(5,18)]),
 "L": shapely.Polygon([(0,0),(20,0),(20,8),(8,8),(8,20),(0,20)]),
 "ring": shapely.box(0,0,20,20).difference(shapely.box(7,7,13,13)),
 "U": shapely.Polygon([(0,0),(20,0),(20,20),(15,20),(15,5),(5,5),(5,20),(0,20)]),
}
for name, poly in regions.items():
    cov = fake_cover(poly, 1.0)
    for mode in ("paper","complete"):
        t=time.perf_counter(); p = plan_patrol(cov, mode=mode); dt=time.perf_counter()-t
        m = p.metrics()
        print(f"{name:9s} {mode:8s} N={m['centers']:4d} vis={m['visited_fraction']:.3f} jumps={m['jumps']:3d} ratio={m['length_ratio']:.3f} rev={m['reverse_legs']} off={np.degrees(m['max_heading_offset']):.0f} {dt*1e3:.0f}ms", check_patrol(p))
    p = plan_patrol(cov, closed=True); print("   closed", p.metrics()['length_ratio'], check_patrol(p))
