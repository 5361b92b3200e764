"""Draw docs/images/upwind_rule.png: the upwind inflow rule (§5) at one open face.

Run: python docs/scripts/upwind_diagram.py  (needs matplotlib; uses kazakami's own
back_trace so the picture is the rule, not a sketch of it)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, FancyArrowPatch  # noqa: E402

from kazakami.boundaries.upwind_inflow import back_trace  # noqa: E402

R, C_DIS, C_NEAR = 0.172765, 0.8, 3.0
OUT = Path(__file__).resolve().parents[1] / "images" / "upwind_rule.png"


def main() -> None:
    rng = np.random.default_rng(3)
    fig, ax = plt.subplots(figsize=(8.6, 4.6), dpi=110)
    # the open face x- at x = 0; inside is x > 0
    ax.axvspan(-1.9, 0.0, color="#e8eef7")
    ax.axvline(0.0, color="#33507a", lw=2)
    ax.axvspan(0.0, C_NEAR * R, color="#fff3c4", alpha=0.7)
    ax.text(-1.85, 1.62, "outside", color="#33507a", fontsize=10)
    ax.text(0.02, 1.62, "candidate band |d_b| < c_near r", fontsize=9, color="#8a6d00")
    # a disordered gas inside
    pts = np.column_stack([rng.uniform(0.05, 1.9, 60), rng.uniform(-1.6, 1.6, 60)])
    x = np.array([[0.22, 0.25, 0.0]])
    u = np.array([[1.6, -0.7, 0.0]])
    p = back_trace(x, u, x[:, 0], u[:, 0], np.array([R]), np.array([R]), C_DIS)[0]
    keep = [x[0, :2], p[:2], np.array([0.05, -1.05])]  # candidate, trace, support example
    for q in pts:
        if min(np.hypot(*(q - k)) for k in keep) > 2 * R * C_DIS + 0.02:
            keep.append(q)
    keep = keep[3:]
    for q in keep:
        ax.add_patch(Circle(q, R, fc="#cfd8e3", ec="#8899aa", lw=0.8))
    # the candidate: near the face, sparse, moving inward faster than v_min
    ax.add_patch(Circle(x[0, :2], R, fc="#f2a25c", ec="#a05010", lw=1.2, zorder=3))
    ax.add_patch(FancyArrowPatch(x[0, :2], x[0, :2] + 0.35 * u[0, :2], arrowstyle="-|>",
                                 mutation_scale=14, color="#a05010", zorder=4))
    ax.text(x[0, 0] + 0.33 * u[0, 0] + 0.03, x[0, 1] + 0.35 * u[0, 1] - 0.07, "u_i", color="#a05010")
    # back-traced ray and the new pending inflow particle touching the face from outside
    ray = np.array([x[0, :2] + 0.15 * u[0, :2] / np.linalg.norm(u[0]), p[:2] - 0.6 * u[0, :2] / np.linalg.norm(u[0])])
    ax.plot(ray[:, 0], ray[:, 1], ls="--", color="#444444", lw=1)
    ax.add_patch(Circle(p[:2], R, fc="#9ad29a", ec="#2c7a2c", lw=1.4, zorder=3))
    ax.add_patch(Circle(p[:2], 2 * R * C_DIS, fill=False, ec="#2c7a2c", ls=":", lw=1.2))
    ax.annotate("new pending particle\nd_b = -r, u = u_i, T = T_i", p[:2], (-1.85, -0.45),
                arrowprops=dict(arrowstyle="->", color="#2c7a2c"), color="#2c7a2c", fontsize=9)
    ax.annotate("exclusion radius 2 r c_dis:\nreject if another particle is inside",
                p[:2] + np.array([-2 * R * C_DIS * 0.7, -2 * R * C_DIS * 0.7]), (-1.85, -1.5),
                arrowprops=dict(arrowstyle="->", color="#2c7a2c"), color="#2c7a2c", fontsize=9)
    ax.annotate("back-trace  p = x_i - (u_i/|u_i|) s", ray[1],
                (-1.85, 1.05), arrowprops=dict(arrowstyle="->", color="#444444"), fontsize=9)
    # open-face support: a virtual neighbour outside, mirrored at 2 r c_dis
    s = np.array([0.05, -1.05])
    ax.add_patch(Circle(s, R, fc="#cfd8e3", ec="#8899aa", lw=0.8))
    v = s - [2 * R * C_DIS + s[0], 0]
    ax.add_patch(Circle(v, R, fill=False, ec="#8899aa", ls="--", lw=1))
    ax.annotate("virtual neighbour (open-face support)", v, (-1.85, -0.95), fontsize=8,
                color="#667788", arrowprops=dict(arrowstyle="->", color="#667788"))
    ax.set_xlim(-1.9, 1.9)
    ax.set_ylim(-1.7, 1.75)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title("Upwind inflow at the open face x- (cross-section)", fontsize=11)
    fig.tight_layout()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT)
    print(OUT)


if __name__ == "__main__":
    main()
