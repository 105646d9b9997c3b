"""The Pareto front both study reports draw (report.py, reconstruct_report.py)."""

import math


def pareto_front(points):
    """The non-dominated points (no other point is both cheaper and more accurate), by cost.

    points: list of (cost, error, payload...). Returns them sorted by cost, each with a strictly
    lower error than every cheaper one."""
    front, best = [], math.inf
    for p in sorted(points, key=lambda p: (p[0], p[1])):
        if p[1] < best:
            front.append(p)
            best = p[1]
    return front
