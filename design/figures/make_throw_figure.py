"""Draws design/figures/throw_angles.png: the angles of a :class:`frisbee_jax.Throw`.

Run from anywhere: ``.venv/bin/python design/figures/make_throw_figure.py``.

The disc attitudes in panels (a) and (b) are not drawn by hand: they are the disc
axis b3 = T(φ, θ) e3 of ``Throw(...).to_state()``, projected on the plane of the
panel, so the picture shows what the code does.  The angles are exaggerated for
legibility (launch angle 20°, nose 15°, roll ±25°, heading 30°).
"""

from pathlib import Path

import jax
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Arc, Ellipse, FancyArrowPatch

import frisbee_jax as fj

jax.config.update("jax_enable_x64", True)  # before any array is made: exact asserts below

OUT = Path(__file__).with_name("throw_angles.png")
DEG = np.pi / 180
DISC_R = 1.0  # drawn disc radius
DISC_HALF_THICKNESS = 0.09
BLUE, RED, GREEN, GREY = "#1f5fa8", "#c0392b", "#2e7d32", "0.45"


def disc_axis(throw: fj.Throw) -> np.ndarray:
    """b3 in N, from the public State: b3 = T e3 = (sin θ, −sin φ cos θ, cos φ cos θ)."""
    s = throw.to_state()
    phi, theta = float(s.phi), float(s.theta)
    return np.array([np.sin(theta), -np.sin(phi) * np.cos(theta), np.cos(phi) * np.cos(theta)])


def arrow(ax, start, end, color="k", lw=1.6, style="-|>", ls="-", mutation=14):
    ax.add_patch(
        FancyArrowPatch(
            start, end, arrowstyle=style, color=color, lw=lw, ls=ls, mutation_scale=mutation
        )
    )


def angle_arc(ax, centre, radius, a0, a1, color, label, label_radius=None, fontsize=10, **kw):
    """An arc from angle a0 to a1 [rad], anticlockwise in the axes, with a label."""
    lo, hi = min(a0, a1), max(a0, a1)
    ax.add_patch(
        Arc(centre, 2 * radius, 2 * radius, theta1=lo / DEG, theta2=hi / DEG, color=color, lw=1.4)
    )
    mid = 0.5 * (a0 + a1)
    r = label_radius or radius * 1.12
    ax.text(
        centre[0] + r * np.cos(mid),
        centre[1] + r * np.sin(mid),
        label,
        color=color,
        fontsize=fontsize,
        **{"ha": "left", "va": "center", **kw},
    )


def edge_on_disc(ax, centre, tilt, color=BLUE, alpha=0.35):
    """A disc seen edge-on, its plane at angle ``tilt`` [rad] to the axes' x axis."""
    ax.add_patch(
        Ellipse(
            centre,
            2 * DISC_R,
            2 * DISC_HALF_THICKNESS,
            angle=tilt / DEG,
            facecolor=color,
            edgecolor=color,
            alpha=alpha,
            lw=1.5,
        )
    )


def setup(ax, title, xlim, ylim):
    ax.set_title(title, loc="left", fontsize=11)
    ax.set_aspect("equal")
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_color("0.8")


def side_view(ax):
    launch, nose = 20 * DEG, 15 * DEG
    b3 = disc_axis(fj.Throw(launch_angle=launch, nose=nose, roll=0.0, heading=0.0))
    # heading 0: the plane of the velocity is x–z; draw b3 in (x, z).
    axis_angle = np.arctan2(b3[2], b3[0])
    plane = axis_angle - np.pi / 2  # the disc plane (edge-on) is perpendicular to b3
    assert abs(plane - (launch + nose)) < 1e-12
    setup(ax, "(a) side view, in the vertical plane of the velocity", (-1.5, 2.6), (-0.9, 1.85))
    o = (0.0, 0.0)
    ax.plot([-1.3, 2.4], [0, 0], color=GREY, ls="--", lw=1)
    ax.text(2.4, -0.08, "horizontal", color=GREY, ha="right", va="top", fontsize=9)
    edge_on_disc(ax, o, plane)
    v_end = 2.2 * np.array([np.cos(launch), np.sin(launch)])
    arrow(ax, o, v_end, color=RED, lw=2)
    ax.text(*(v_end + (0.05, -0.02)), "velocity v", color=RED, fontsize=10, va="center")
    ax.plot(
        [0, 2.35 * np.cos(plane)], [0, 2.35 * np.sin(plane)], color=BLUE, ls=":", lw=1.2
    )  # the disc plane, extended
    ax.text(
        2.2 * np.cos(plane) - 0.05, 2.2 * np.sin(plane) + 0.04, "disc plane", color=BLUE,
        fontsize=10, ha="right", va="bottom",
    )  # fmt: skip
    b3_end = 1.35 * np.array([np.cos(axis_angle), np.sin(axis_angle)])
    arrow(ax, o, b3_end, color=BLUE)
    ax.text(*(b3_end + (-0.05, 0.04)), "b3 (disc axis)", color=BLUE, ha="right", fontsize=10)
    angle_arc(ax, o, 1.25, 0.0, launch, RED, "launch_angle", fontsize=9.5)
    angle_arc(ax, o, 1.75, launch, plane, BLUE, "nose = α(0)", fontsize=9.5)
    ax.text(
        -1.4, -0.55,
        "nose > 0: leading edge above v,\nthe air meets the underside (α > 0).\n"
        "heading = roll = 0:  θ = −(launch_angle + nose), φ = 0",
        fontsize=8.5, va="top",
    )  # fmt: skip
    arrow(ax, (1.75, -0.8), (2.15, -0.8), lw=1, mutation=9)
    arrow(ax, (1.75, -0.8), (1.75, -0.4), lw=1, mutation=9)
    ax.text(2.1, -0.72, "forward", fontsize=8, ha="center", va="bottom")
    ax.text(1.8, -0.38, "z up", fontsize=8, va="bottom")


def behind_view(ax):
    setup(ax, "(b) looking along v, from behind the thrower", (-3.1, 3.1), (-1.55, 1.85))
    ax.text(-3.0, 1.75, "thrower's left", fontsize=8.5, va="top", color=GREY)
    ax.text(3.0, 1.75, "thrower's right", fontsize=8.5, va="top", ha="right", color=GREY)
    for centre_x, roll, label in (
        (-1.55, -25 * DEG, "RHBH hyzer (roll < 0)\nleft edge down"),
        (1.55, 25 * DEG, "anhyzer (roll > 0)\nright edge down"),
    ):
        throw = fj.Throw(launch_angle=0.1, nose=0.05, roll=roll, heading=0.0)
        b3 = disc_axis(throw)
        # Heading 0: e_r = (0, −1, 0); e_u = e_r × e_v.  Picture x = e_r, picture y = e_u.
        e_v = np.array([np.cos(0.1), 0.0, np.sin(0.1)])
        e_r = np.array([0.0, -1.0, 0.0])
        e_u = np.cross(e_r, e_v)
        bx, by = b3 @ e_r, b3 @ e_u
        axis_angle = np.arctan2(by, bx)  # measured from the picture's x axis (right)
        assert abs((np.pi / 2 - axis_angle) - roll) < 1e-12  # tilted by roll towards the right
        c = np.array([centre_x, -0.25])
        edge_on_disc(ax, c, axis_angle - np.pi / 2)
        ax.plot([c[0], c[0]], [c[1], c[1] + 1.5], color=GREY, ls="--", lw=1)
        ax.text(c[0], c[1] + 1.52, "e_u", color=GREY, fontsize=8.5, ha="center", va="bottom")
        tip = c + 1.3 * np.array([np.cos(axis_angle), np.sin(axis_angle)])
        arrow(ax, c, tip, color=BLUE)
        ax.text(*(tip + (0.06 * np.sign(roll), 0.0)), "b3", color=BLUE, fontsize=10,
                ha="left" if roll > 0 else "right")  # fmt: skip
        angle_arc(ax, c, 0.95, np.pi / 2, axis_angle, GREEN, "roll", fontsize=9.5,
                  ha="center", va="bottom", label_radius=1.05)  # fmt: skip
        ax.plot(*c, "o", color=RED, ms=5)
        ax.text(c[0], c[1] - 0.62, label, ha="center", va="top", fontsize=9.5)
    ax.text(
        0.0, 1.45, "v points into the page (●)", fontsize=8.5, ha="center", color=RED
    )  # fmt: skip


def top_view(ax):
    heading = 30 * DEG
    setup(ax, "(c) top view: heading and spin", (-1.6, 2.7), (-1.45, 1.9))
    o = np.zeros(2)
    arrow(ax, (-1.4, -1.25), (-0.8, -1.25), lw=1, mutation=9)
    arrow(ax, (-1.4, -1.25), (-1.4, -0.65), lw=1, mutation=9)
    ax.text(-0.77, -1.25, "+x", fontsize=9, va="center")
    ax.text(-1.4, -0.62, "+y", fontsize=9, va="bottom", ha="center")
    ax.plot([0, 2.4], [0, 0], color=GREY, ls="--", lw=1)
    ax.text(2.4, -0.06, "+x", color=GREY, ha="right", va="top", fontsize=9)
    v_end = 2.2 * np.array([np.cos(heading), np.sin(heading)])
    arrow(ax, o, v_end, color=RED, lw=2)
    ax.text(*(v_end + (0.05, 0.0)), "v (horizontal\npart)", color=RED, fontsize=9.5,
            va="center")  # fmt: skip
    angle_arc(ax, o, 1.5, 0.0, heading, RED, "heading", fontsize=9.5)
    ax.add_patch(Ellipse((0, 0), 2 * 0.75, 2 * 0.75, facecolor=BLUE, alpha=0.2, edgecolor=BLUE))
    # Clockwise spin arrow: from 160° down to −100° on a circle of radius 0.5.
    r, a0, a1 = 0.5, 160 * DEG, -110 * DEG
    ts = np.linspace(a0, a1, 60)
    ax.plot(r * np.cos(ts[:-3]), r * np.sin(ts[:-3]), color=BLUE, lw=1.8)
    arrow(ax, (r * np.cos(ts[-4]), r * np.sin(ts[-4])), (r * np.cos(ts[-1]), r * np.sin(ts[-1])),
          color=BLUE, lw=1.8)  # fmt: skip
    ax.text(-1.5, 1.8, "spin < 0: clockwise seen from above\n(right-hand backhand, RHBH);\n"
            "spin > 0: anticlockwise (RHFH)", color=BLUE, fontsize=9, va="top")  # fmt: skip


def wind_view(ax):
    setup(ax, "(d) top view: wind direction = where the wind blows to", (-2.5, 2.5), (-1.7, 1.75))
    arrow(ax, (-2.35, 1.45), (-1.55, 1.45), color=RED, lw=2.5, mutation=14)
    ax.text(-1.5, 1.45, "throw along +x\n(heading 0)", color=RED, va="center", fontsize=8.5)
    cases = (
        (0.0, "0: tailwind", "left", "center"),
        (np.pi, "π: headwind", "right", "center"),
        (np.pi / 2, "π/2: blows towards +y\n(wind from the right)", "center", "bottom"),
        (-np.pi / 2, "−π/2: blows towards −y\n(wind from the left)", "center", "top"),
    )
    for direction, label, ha, va in cases:
        d = np.array([np.cos(direction), np.sin(direction)])
        arrow(ax, 0.3 * d, 1.05 * d, color=GREEN, lw=1.8)
        ax.text(*(1.12 * d), label, color=GREEN, ha=ha, va=va, fontsize=8.5)
    generic = 140 * DEG
    g = np.array([np.cos(generic), np.sin(generic)])
    arrow(ax, (0, 0), 1.0 * g, color="k", lw=1.0, mutation=10)
    ax.text(*(1.05 * g), "W", fontsize=10, ha="right", va="bottom")
    ax.plot([0, 0.6], [0, 0], color="k", lw=0.8, ls=":")
    angle_arc(ax, (0, 0), 0.55, 0.0, generic, "k", "direction", fontsize=8.5,
              label_radius=0.62, ha="left", va="bottom")  # fmt: skip
    ax.text(
        2.45, -1.65, "from +x towards +y [rad];\ntailwind when direction = heading",
        fontsize=8, ha="right", va="bottom", color=GREY,
    )  # fmt: skip


def main():
    fig = Figure(figsize=(10.5, 7.6), layout="constrained")
    axes = fig.subplots(2, 2)
    side_view(axes[0, 0])
    behind_view(axes[0, 1])
    top_view(axes[1, 0])
    wind_view(axes[1, 1])
    fig.suptitle(
        "frisbee_jax.Throw: angles and signs (x forward, y left, z up; angles exaggerated)",
        fontsize=12,
    )
    fig.savefig(OUT, dpi=80)
    print(f"wrote {OUT} ({OUT.stat().st_size / 1024:.0f} kB)")


if __name__ == "__main__":
    main()
