#!/usr/bin/env python3
"""The side-by-side run's summary: medians and ranges per renderer, the peers' time over
whitted's round by round (median and range), and the targets.

Usage: summary.py TIMES.txt [PICTURES.txt]
TIMES.txt lines: "<renderer> <whole seconds> <render seconds>", several rounds.
"""
import statistics
import sys
from collections import defaultdict

# How many times whitted must be faster: (peer, phase) -> factor.
TARGETS = {("povray", "whole"): 10, ("mitsuba", "whole"): 4, ("povray", "render"): 6, ("mitsuba", "render"): 3}


def spread(v):
    return f"{statistics.median(v):.3f} [{min(v):.3f}, {max(v):.3f}]"


def main():
    rounds = defaultdict(list)
    for line in open(sys.argv[1]):
        name, whole, render = line.split()
        rounds[name].append((float(whole), float(render)))
    print(f"{'renderer':<16} {'whole command, s':>26} {'render phase, s':>26}")
    for name, v in rounds.items():
        print(f"{name:<16} {spread([w for w, _ in v]):>26} {spread([r for _, r in v]):>26}")
    print()
    print("peer time / whitted time, per round (median [range]), and the target")
    for backend in ("whitted-embree", "whitted-native"):
        for peer in ("povray", "mitsuba"):
            for k, phase in enumerate(("whole", "render")):
                ratios = [p[k] / w[k] for p, w in zip(rounds[peer], rounds[backend])]
                target = TARGETS[(peer, phase)]
                met = "met" if statistics.median(ratios) >= target else "not met"
                print(f"  {peer:>8} / {backend:<15} {phase:<7} {spread(ratios):>24}  target >= {target}: {met}")
    if len(sys.argv) > 2:
        print()
        print(open(sys.argv[2]).read().rstrip())


if __name__ == "__main__":
    main()
