"""Single-unit selectivity (paper Section 6.1, Figure 10F): units of the internal state whose
thresholded activation alone predicts a game feature.

For every unit a threshold and a direction (feature present above or below it) are chosen on
one random half of the states to maximise balanced accuracy; the unit is scored by the
balanced accuracy of that rule on the other half, so a unit is never credited with an
accuracy it only reached by fitting its threshold.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Candidate thresholds per unit: this many quantiles of its activation.
QUANTILES = 48


@dataclass(frozen=True)
class UnitSelectivity:
    unit: int
    accuracy: float  # held-out balanced accuracy of the threshold rule
    threshold: float
    above: bool  # True: the feature is predicted when activation > threshold


def _balanced(pred: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Balanced accuracy of boolean predictions ``pred`` (N, ...) for labels ``y`` (N,)."""
    yy = y.reshape(-1, *([1] * (pred.ndim - 1)))
    tpr = (pred & yy).sum(0) / max(int(y.sum()), 1)
    tnr = (~pred & ~yy).sum(0) / max(int((~y).sum()), 1)
    return 0.5 * (tpr + tnr)


def unit_selectivity(core: np.ndarray, y: np.ndarray, top: int = 5, seed: int = 0,
                     max_samples: int = 6000) -> list[UnitSelectivity]:
    """The ``top`` most discriminating units of ``core`` (N, D) for the labels ``y`` (N,)."""
    core = np.asarray(core, np.float64)
    y = np.asarray(y, bool)
    if core.ndim != 2 or len(core) != len(y):
        raise ValueError(f"core must be (N, D) and y (N,), got {core.shape} and {y.shape}")
    if y.all() or not y.any():
        raise ValueError("the feature is constant: selectivity needs positive and negative "
                         "states")
    rng = np.random.default_rng(seed)
    idx = rng.permutation(len(y))[:max_samples]
    fit, test = idx[: len(idx) // 2], idx[len(idx) // 2:]
    thresholds = np.quantile(core[fit], np.linspace(0.02, 0.98, QUANTILES), axis=0)  # (Q, D)
    acc_fit = _balanced(core[fit, None, :] > thresholds[None], y[fit])  # (Q, D)
    above = acc_fit >= 1.0 - acc_fit
    best_q = np.argmax(np.maximum(acc_fit, 1.0 - acc_fit), axis=0)  # (D,)
    units = np.arange(core.shape[1])
    thr = thresholds[best_q, units]
    up = above[best_q, units]
    pred = core[test] > thr[None]
    pred = np.where(up[None], pred, ~pred)
    acc = _balanced(pred, y[test])
    order = np.argsort(-acc)[:top]
    return [UnitSelectivity(int(u), float(acc[u]), float(thr[u]), bool(up[u])) for u in order]


def plot_selectivity(core: np.ndarray, features: dict[str, np.ndarray],
                     best: dict[str, UnitSelectivity], path: Path, titles: dict[str, str]
                     ) -> Path:
    """Activation histograms of each feature's best unit, feature present vs absent."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from baselines.analysis.outputs import save_figure

    names = list(best)
    cols = min(3, len(names))
    rows = int(np.ceil(len(names) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names, strict=False):
        s, y = best[name], features[name]
        x = core[:, s.unit]
        bins = np.linspace(x.min(), x.max() + 1e-9, 30)
        ax.hist(x[~y], bins=bins, alpha=0.6, density=True, label="absent")
        ax.hist(x[y], bins=bins, alpha=0.6, density=True, label="present")
        ax.axvline(s.threshold, color="black", lw=1)
        ax.set_title(f"{titles.get(name, name)}\nunit {s.unit}: {s.accuracy:.2f}", fontsize=9)
    for ax in axes.flat[len(names):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)
