"""Medians and spread of timing.tsv's render times, and each filter's ratio to bilinear."""
import statistics
import sys
from collections import defaultdict

times = defaultdict(list)
loads = defaultdict(list)
lines = open(sys.argv[1]).read().split("\n")[1:]
for line in filter(None, lines):
    scene, _, f, load, s = line.split("\t")
    times[(scene, f)].append(float(s))
    loads[(scene, f)].append(float(load))
for scene in sorted({k[0] for k in times}):
    base = statistics.median(times[(scene, "bilinear")])
    for f in ["bilinear", "ewa", "trilinear"]:
        t = times[(scene, f)]
        m = statistics.median(t)
        load = statistics.median(loads[(scene, f)])
        print(f"{scene}\t{f}\trender median {m:.3f} s [{min(t):.3f}, {max(t):.3f}]\t{m / base:.2f}x bilinear\tload {load:.3f} s")
