"""The Pareto front of (time, error) points: those no other point beats on both, fastest first."""


def pareto_front(points):
    front, best = [], float("inf")
    for t, e in sorted(points):
        if e < best:
            front.append((t, e))
            best = e
    return front
