"""Matplotlib drawings of the Stewart platform (thesis fig. 2.7 and 2.9).

:func:`draw_joint_layout` is the top view of the joint circles (fig. 2.7: base joints green,
platform joints red, origin blue); :func:`draw_platform` the 3-D structure at a pose (fig. 2.9)
with each leg coloured by how much of its stroke it uses. Matplotlib is imported when a drawing
is made, not when the package is imported.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._validation import as_vector, check_options

if TYPE_CHECKING:
    from .stewart import StewartPlatform

__all__ = ["draw_joint_layout", "draw_platform"]


def draw_joint_layout(platform: StewartPlatform, ax: object = None, **options: object) -> object:
    """Top view of the base and platform joints at the neutral pose (thesis fig. 2.7).

    Args:
        platform: The :class:`StewartPlatform`.
        ax: A 2-D matplotlib axes; a new figure is made when None.
        **options: ``labels`` (bool, default True): number the joints.

    Returns:
        The axes.
    """
    check_options("draw_joint_layout", options, ("labels",))
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    base, top = platform.base_joints, platform.platform_joints
    ax.plot(*np.vstack([base, base[:1]])[:, :2].T, "g-", lw=0.8)
    ax.plot(*np.vstack([top, top[:1]])[:, :2].T, "r-", lw=0.8)
    ax.plot(base[:, 0], base[:, 1], "go", label="base joints B")
    ax.plot(top[:, 0], top[:, 1], "ro", label="platform joints P")
    ax.plot(0.0, 0.0, "bo", label="origin")
    for p, b in zip(platform.platform_anchors, platform.base_anchors, strict=True):
        ax.plot([p[0], b[0]], [p[1], b[1]], color="0.6", lw=0.6, ls="--")
    if options.get("labels", True):
        for i in range(6):
            ax.annotate(f"B{i + 1}", base[i, :2] * 1.08, ha="center", va="center", color="g")
            ax.annotate(f"P{i + 1}", top[i, :2] * 1.25, ha="center", va="center", color="r")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Stewart platform joints (top view)")
    ax.legend(loc="lower left", fontsize="small")
    return ax


def draw_platform(
    platform: StewartPlatform, pose: object, ax: object = None, **options: object
) -> object:
    """3-D drawing of the platform at ``pose`` (thesis fig. 2.9).

    Legs are coloured from green (mid-stroke) to red (at a stroke end); a leg outside its
    stroke is drawn black and dashed.

    Args:
        platform: The :class:`StewartPlatform`.
        pose: ``(6,)`` pose [m, rad].
        ax: A 3-D matplotlib axes; a new figure is made when None.
        **options: ``title`` (str), ``frame`` (bool, default True: draw the platform axes).

    Returns:
        The axes.
    """
    check_options("draw_platform", options, ("frame", "title"))
    import matplotlib.pyplot as plt
    from matplotlib import colormaps

    pose = as_vector("pose", pose, 6)
    if ax is None:
        fig = plt.figure(figsize=(6, 5))
        ax = fig.add_subplot(projection="3d")
    top, base = platform.joint_positions(pose)
    usage = np.abs(platform.stroke_usage(pose))
    ring_base = platform.base_joints
    ax.plot(*np.vstack([ring_base, ring_base[:1]]).T, color="g", lw=1.5)
    order = np.argsort(np.arctan2(top[:, 1] - pose[1], top[:, 0] - pose[0]))
    ring_top = top[order]
    ax.plot(*np.vstack([ring_top, ring_top[:1]]).T, color="r", lw=1.5)
    cmap = colormaps["RdYlGn_r"]
    for leg in range(6):
        segment = np.vstack([base[leg], top[leg]]).T
        if usage[leg] > 1.0:
            ax.plot(*segment, color="k", lw=2.0, ls="--")
        else:
            ax.plot(*segment, color=cmap(float(usage[leg])), lw=2.5)
    ax.scatter(*top.T, color="r", s=12)
    ax.scatter(*base.T, color="g", s=12)
    if options.get("frame", True):
        from .rotation import rotation_matrix

        rot = rotation_matrix(*pose[3:])
        for axis, color in zip(rot.T, ("r", "g", "b"), strict=True):
            ax.quiver(*pose[:3], *(0.3 * axis), color=color, lw=1.0)
    reach = 1.1 * platform.base_radius
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_zlim(0.0, platform.max_length + 0.2)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    default = "pose " + ", ".join(f"{v:.3g}" for v in pose)
    ax.set_title(str(options.get("title", default)))
    return ax
