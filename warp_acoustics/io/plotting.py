"""Figures: SPH against theory over the whole domain plus the scene's detail windows.

matplotlib is imported when a figure is drawn (as in io/output.py), not when the package is.
"""

from __future__ import annotations

import numpy as np


def comparison_figure(result, path) -> None:
    """Panel (a): p over the whole domain, SPH vs theory; (b), (c), ...: the scene's details."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scene = result.scene
    panels = [("whole domain", (scene.x_min, scene.x_max))] + list(scene.details)
    fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 3.8), squeeze=False)
    x, p, pe = result.x, result.p, result.p_exact
    for n, (ax, (title, (lo, hi))) in enumerate(zip(axes[0], panels)):
        sel = (x >= lo) & (x <= hi)
        every = max(1, int(sel.sum() // 120)) if n == 0 else max(1, int(sel.sum() // 60))
        # SPH as open markers underneath, the theory drawn over them: in panel (a)
        # hundreds of dots would otherwise hide the line they agree with
        ax.plot(x[sel][::every], p[sel][::every], "o", ms=3.0 if n else 2.5, mfc="none", mew=0.6,
                color="tab:red", alpha=0.8, label="SPH", zorder=2)
        ax.plot(x[sel], pe[sel], "-", color="k", lw=1.0, label="theory", zorder=3)
        if n == 0:
            for z in scene.zones:
                ax.axvspan(z.x_min, z.x_max, color="0.9", zorder=0)
            ax.axvspan(np.nan, np.nan, color="0.9", label="source zone")
        ax.set_xlim(lo, hi)
        ax.set_title(f"({chr(97 + n)}) {title}", fontsize=10)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("sound pressure p (Pa)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    m = result.metrics
    fig.suptitle(f"{scene.name}: t = {result.t:.3g} s, dx = {result.config.dx:g} m, "
                 f"h/dx = {result.config.h_ratio:g}, {result.config.kernel}; "
                 f"rms error {m['rms_error_rel']:.2e}, max {m['max_error_rel']:.2e} (of p_ref)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130, format="png")
    plt.close(fig)
