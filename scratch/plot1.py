import sys; sys.path.insert(0,'.'); sys.path.insert(0,'tests')
import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
import shapely, numpy as np
from hexpatch import fake_cover
from coverage_opt.patrol import plan_patrol
from coverage_opt.plotting.patrol import draw_patrol
regions = {
 "square": shapely.box(0,0,20,20),
 "triangle": shapely.Polygon([(0,0),(30,0),(5,18)]),
 "ring": shapely.box(0,0,20,20).difference(shapely.box(7,7,13,13)),
 "U": shapely.Polygon([(0,0),(20,0),(20,20),(15,20),(15,5),(5,5),(5,20),(0,20)]),
}
fig, axs = plt.subplots(2,4, figsize=(24,12))
for j,(name, poly) in enumerate(regions.items()):
    cov = fake_cover(poly, 1.0)
    for i,mode in enumerate(("paper","complete")):
        draw_patrol(axs[i,j], plan_patrol(cov, mode=mode), disks=False); axs[i,j].set_title(f"{name} {mode}")
fig.savefig("scratch/p1.png", dpi=60)
