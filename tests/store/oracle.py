"""A plain-Python oracle for the store tests: orientation signs with Python integers, and the
paper's triple order, written out independently of service.core."""

from itertools import combinations


def triple_order(n):
    """Triples (1-based) grouped by largest index, lexicographic inside."""
    return [(i, j, k) for k in range(3, n + 1) for i, j in combinations(range(1, k), 2)]


def det(p, q, r):
    return (p[0] - r[0]) * (q[1] - r[1]) - (p[1] - r[1]) * (q[0] - r[0])


def sign_string(points):
    """The sign vector of integer points as a '+'/'-'/'0' string."""
    out = []
    for i, j, k in triple_order(len(points)):
        d = det(points[i - 1], points[j - 1], points[k - 1])
        out.append("+" if d > 0 else "-" if d < 0 else "0")
    return "".join(out)


def code_of(signs):
    """The bit mask of the '-' signs, first sign most significant."""
    return int("".join("1" if c == "-" else "0" for c in signs), 2)


def strictly_between(m, a, b):
    """m lies strictly inside the segment ab (the three points being collinear)."""
    return (a[0] - m[0]) * (b[0] - m[0]) + (a[1] - m[1]) * (b[1] - m[1]) < 0
