# Issue 14 item 3: the unknowns that move the heavy and light tasks (data/unknowns.yaml),
# fitted to Tables 4.2 and 4.4 (the fit set), then tested on every other thesis result
# (the held-out set: Tables 4.5 and 4.8, Sec. 4.3.1's < 1 deg, Sec. 4.3.2's joint-6
# 1.04 deg, Sec. 4.3.3's "virtually unresponsive", Fig. 4.5's factor of 10).
# Cost: (40 + 4) points x (41 + 56) simulated s, then the default reading on the fit and
# held-out runs (97 + 41 + 162 + 99 + 56 + 20 s) and the calibrated one on the held-out
# runs (~440 s): ~5200 simulated s, ~32 core-minutes; ~20 min on 2 cores.
name: thesis-fit
description: "the unknowns fitted to Tables 4.2 and 4.4, tested on the other Chapter 4 results"
unknowns: [all]
fit: [heavy_peak, heavy_mean, heavy_insertion, light_peak, light_mean]
design: {kind: latin_hypercube, samples: 40, seed: 14}
refine: 4
