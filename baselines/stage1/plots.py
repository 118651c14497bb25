"""The Stage 1 evaluation picture (matplotlib, Agg): ``evaluation.png`` of ``evaluate``.

Left: fraction of each snippet tracked from its start by the snippet's expert, by the NPMP
decoder driven by its encoder, and by holding the reference pose (zero residual), training
and held-out snippets apart. Right: time upright and distance covered by random AR(1)
latents through the decoder against random joint actions.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from baselines.common.files import atomic_path

#: (row key, legend label, colour) of the tracking bars.
TRACKING_BARS = (("expert_fraction", "expert", "tab:blue"),
                 ("npmp_fraction", "NPMP decoder", "tab:orange"),
                 ("hold_fraction", "hold reference pose", "tab:gray"))


def plot_evaluation(evaluation: Mapping, path: str | Path) -> None:
    """Writes ``evaluation`` (the ``evaluation.json`` dict of ``evaluate``) as a PNG."""
    from baselines.common.extras import require

    matplotlib = require("matplotlib", "to plot the Stage 1 evaluation")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sorted(evaluation["tracking"], key=lambda r: (r.get("split") != "train", r["snippet"]))
    random = evaluation["random"]
    n = len(rows)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(5.0 + 0.45 * n, 4.4),
                                 gridspec_kw={"width_ratios": [max(n, 3), 3]})
    x = np.arange(n)
    width = 0.8 / len(TRACKING_BARS)
    for k, (key, label, colour) in enumerate(TRACKING_BARS):
        values = [r.get(key, np.nan) for r in rows]
        mean = np.nanmean(values) if np.isfinite(values).any() else np.nan
        ax.bar(x + (k - 1) * width, values, width, color=colour,
               label=f"{label} (mean {mean:.2f})")
    ax.set_xticks(x, [r["snippet"] + ("*" if r.get("split") == "held-out" else "")
                      for r in rows], rotation=60, ha="right", fontsize=7)
    ax.set_ylim(0, 1.3)
    ax.set_yticks(np.linspace(0, 1, 6))
    ax.set_ylabel("fraction of snippet tracked from its start")
    ax.set_title("Tracking (* held out of distillation)", fontsize=9)
    ax.legend(fontsize=7, loc="upper center", ncol=3, frameon=False)
    names = [("random_latents", "random latents", "tab:orange"),
             ("random_joints", "random joints", "tab:gray")]
    upright = [random[k]["upright_seconds"] for k, _, _ in names]
    distance = [random[k]["distance_m"] for k, _, _ in names]
    bars = bx.bar([0, 1], upright, 0.6, color=[c for _, _, c in names])
    for bar, d in zip(bars, distance):
        bx.text(bar.get_x() + bar.get_width() / 2, bar.get_height(), f"{d:.2f} m",
                ha="center", va="bottom", fontsize=7)
    bx.set_xticks([0, 1], [label.replace(" ", "\n") for _, label, _ in names], fontsize=8)
    bx.set_ylabel("time upright (s); label: distance covered")
    ratio = upright[0] / max(upright[1], 1e-9)
    bx.set_title(f"Random actions\n(upright ratio {ratio:.1f}x)", fontsize=9)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
