"""Drawing helpers shared by the book's schematics (block diagrams drawn with matplotlib patches)."""
from __future__ import annotations

import numpy as np


def _box(ax, x, y, text, w=1.3, h=0.7, fc="#eef3fb", fontsize=10):
    from matplotlib.patches import FancyBboxPatch
    ax.add_patch(FancyBboxPatch((x - w / 2, y - h / 2), w, h, boxstyle="round,pad=0.02",
                                fc=fc, ec="#1f3b68", lw=1.2))
    ax.text(x, y, text, ha="center", va="center", fontsize=fontsize)
    return (x - w / 2, x + w / 2, y - h / 2, y + h / 2)


def _sum(ax, x, y, r=0.18, signs=None):
    from matplotlib.patches import Circle
    ax.add_patch(Circle((x, y), r, fc="white", ec="#1f3b68", lw=1.2))
    ax.text(x, y, "Σ", ha="center", va="center", fontsize=9)
    for pos, s in (signs or {}).items():
        dx, dy = {"left": (-0.28, 0.17), "bottom": (0.17, -0.3), "top": (0.17, 0.28),
                  "right": (0.28, 0.17)}[pos]
        ax.text(x + dx, y + dy, s, ha="center", va="center", fontsize=10)


def _arrow(ax, pts, label=None, label_at=0, offset=(0, 0.15), fontsize=10):
    """Poly-line through ``pts`` with an arrow head at the last point."""
    pts = np.asarray(pts, float)
    for p, q in zip(pts[:-2], pts[1:-1]):
        ax.plot([p[0], q[0]], [p[1], q[1]], color="k", lw=1.1)
    ax.annotate("", xy=pts[-1], xytext=pts[-2],
                arrowprops=dict(arrowstyle="-|>", color="k", lw=1.1, shrinkA=0, shrinkB=0))
    if label:
        p, q = pts[label_at], pts[label_at + 1]
        ax.text((p[0] + q[0]) / 2 + offset[0], (p[1] + q[1]) / 2 + offset[1], label,
                ha="center", va="bottom", fontsize=fontsize)


def _canvas(w, h, figsize):
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=figsize)
    ax.set_xlim(0, w)
    ax.set_ylim(0, h)
    ax.set_aspect("equal")
    ax.axis("off")
    return fig, ax
