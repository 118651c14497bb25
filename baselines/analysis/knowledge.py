"""Knowledge probes of the agent's internal state (paper Section 6.1, appendix "Knowledge
Representation", Table "acc:knowledge_fea", Figure 10).

For every game feature of ``features.FEATURES`` three classifiers are compared:

1. logistic regression on the raw observations, five consecutive frames concatenated (the
   paper's footnote: velocities and a short-term memory);
2. logistic regression on the agent's internal state (the policy's ``representation``: the
   LSTM state of a recurrent agent, as in the paper; the torso output, i.e. the policy head's
   input, of a feed-forward one such as a BoxHead Stage 3 agent);
3. a two-layer MLP on the internal state.

Scores are balanced accuracies under repeated stratified 3-fold cross-validation (5
repetitions, the appendix's protocol); a two-sided t-test (``scipy.stats.ttest_rel``, paired
because all classifiers see the same splits) compares LR vs MLP on the internal state (the
table's asterisks) and LR on raw observations vs LR on the internal state. Future features
(the feature ``h`` steps later) are probed with LR on the internal state at several horizons
(Figure 10E). t-SNE embeddings of raw observations and internal states are coloured by the
decision-tree labels (Figure 10B), and ``selectivity`` finds single discriminating units
(Figure 10F).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.analysis.features import (
    FEATURE_NAMES,
    FEATURES,
    LABELS,
    decision_tree_labels,
    game_features,
)
from baselines.analysis.outputs import (
    agent_line,
    bar,
    figure_path,
    markdown_table,
    save_figure,
    write_analysis,
)
from baselines.analysis.rollout import Rollout
from baselines.analysis.selectivity import UnitSelectivity, plot_selectivity, unit_selectivity

#: Raw-observation frames concatenated for the raw probe (paper footnote).
FRAMES = 5
FOLDS, REPEATS = 3, 5
TITLES = {f.name: f.title for f in FEATURES}


@dataclass
class Dataset:
    """States of the analysed players, pooled over games."""

    raw: np.ndarray  # (N, FRAMES * F) stacked raw observations
    core: np.ndarray  # (N, D) internal state
    features: dict[str, np.ndarray]  # name -> (N,) bool, the feature at the same state
    labels: np.ndarray  # (N,) index into features.LABELS
    game: np.ndarray  # (N,) game index
    future: dict[int, dict[str, np.ndarray]]  # horizon -> name -> (N,) bool, NaN-free
    valid: dict[int, np.ndarray]  # horizon -> (N,) bool, the state has a future in its game


def stack_frames(obs: np.ndarray, frames: int = FRAMES) -> np.ndarray:
    """(T, ..., F) -> (T, ..., frames * F): frames t-frames+1 .. t (the first frame repeated
    before the start), oldest first."""
    idx = np.clip(np.arange(len(obs))[:, None] + np.arange(-frames + 1, 1)[None], 0, None)
    stacked = obs[idx]  # (T, frames, ..., F)
    stacked = np.moveaxis(stacked, 1, -2)  # (T, ..., frames, F)
    return stacked.reshape(*stacked.shape[:-2], -1)


def build_dataset(rollouts: Sequence[Rollout], horizons: Sequence[int] = (),
                  frames: int = FRAMES) -> Dataset:
    """Pools every analysed player's states of ``rollouts``; raises if the agent exposes no
    internal state."""
    raws, cores, games, labs = [], [], [], []
    feats: dict[str, list[np.ndarray]] = {n: [] for n in FEATURE_NAMES}
    fut: dict[int, dict[str, list[np.ndarray]]] = {h: {n: [] for n in FEATURE_NAMES}
                                                   for h in horizons}
    valid: dict[int, list[np.ndarray]] = {h: [] for h in horizons}
    for g, ro in enumerate(rollouts):
        if ro.core is None:
            raise ValueError("the agent exposes no internal state (no representation, no "
                             "recurrent state); the knowledge probes need one")
        f = game_features(ro.recording)
        lab = decision_tree_labels(f)
        players = list(ro.players)
        t = ro.recording.n_steps
        raws.append(stack_frames(ro.observations, frames).transpose(1, 0, 2).reshape(
            t * len(players), -1))
        cores.append(ro.core.transpose(1, 0, 2).reshape(t * len(players), -1))
        games.append(np.full(t * len(players), g))
        labs.append(lab[:, players].T.reshape(-1))
        for n in FEATURE_NAMES:
            feats[n].append(f[n][:, players].T.reshape(-1))
        for h in horizons:
            ok = np.arange(t) < t - h
            valid[h].append(np.tile(ok, len(players)))
            for n in FEATURE_NAMES:
                shifted = np.zeros_like(f[n][:, players])
                shifted[: max(t - h, 0)] = f[n][h:, players]
                fut[h][n].append(shifted.T.reshape(-1))
    cat = np.concatenate
    return Dataset(cat(raws), cat(cores), {n: cat(v) for n, v in feats.items()}, cat(labs),
                   cat(games), {h: {n: cat(v) for n, v in d.items()} for h, d in fut.items()},
                   {h: cat(v) for h, v in valid.items()})


def _model(kind: str, seed: int) -> Any:
    from sklearn.linear_model import LogisticRegression
    from sklearn.neural_network import MLPClassifier
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    if kind == "lr":
        return make_pipeline(StandardScaler(), LogisticRegression(max_iter=500,
                                                                  class_weight="balanced"))
    if kind == "mlp":
        return make_pipeline(StandardScaler(), MLPClassifier((64, 64), max_iter=300,
                                                             random_state=seed))
    raise ValueError(f"classifier must be 'lr' or 'mlp', got {kind!r}")


def probe_accuracy(x: np.ndarray, y: np.ndarray, kind: str = "lr", folds: int = FOLDS,
                   repeats: int = REPEATS, seed: int = 0) -> np.ndarray:
    """Balanced accuracies (folds * repeats,) of a classifier under repeated stratified
    k-fold cross-validation (scikit-learn)."""
    from baselines.common.extras import require

    require("sklearn", "for the knowledge probes")
    from sklearn.model_selection import RepeatedStratifiedKFold, cross_val_score

    cv = RepeatedStratifiedKFold(n_splits=folds, n_repeats=repeats, random_state=seed)
    return cross_val_score(_model(kind, seed), x, np.asarray(y, bool), cv=cv,
                           scoring="balanced_accuracy")


def _subsample(y: np.ndarray, max_samples: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of at most ``max_samples`` states, keeping the class ratio."""
    idx = np.arange(len(y))
    if len(y) <= max_samples:
        return idx
    keep = []
    for cls in (False, True):
        members = idx[y == cls]
        k = max(1, int(round(max_samples * len(members) / len(y))))
        keep.append(rng.choice(members, min(k, len(members)), replace=False))
    return np.sort(np.concatenate(keep))


def _p_value(a: np.ndarray, b: np.ndarray) -> float:
    from scipy import stats

    if np.allclose(a, b):
        return 1.0
    return float(stats.ttest_rel(a, b, alternative="two-sided").pvalue)


def stars(p: float) -> str:
    """Significance marks of the paper's table: *** p<.001, ** <.01, * <.05, . <.1."""
    if not np.isfinite(p):
        return ""
    return next((s for limit, s in ((1e-3, "***"), (1e-2, "**"), (5e-2, "*"), (0.1, "."))
                 if p < limit), "")


def _enough(y: np.ndarray, min_positives: int) -> bool:
    return int(y.sum()) >= min_positives and int((~y).sum()) >= min_positives


def knowledge_probes(raw: np.ndarray, core: np.ndarray, features: dict[str, np.ndarray],
                     mlp: bool = True, min_positives: int = 10, max_samples: int = 4000,
                     folds: int = FOLDS, repeats: int = REPEATS, seed: int = 0,
                     show_progress: bool = True) -> dict[str, dict[str, Any]]:
    """Per feature: accuracies of LR on ``raw``, LR on ``core`` and (``mlp``) an MLP on
    ``core``, and the t-tests. Features with fewer than ``min_positives`` positive or
    negative states are reported as skipped."""
    rng = np.random.default_rng(seed)
    out: dict[str, dict[str, Any]] = {}
    for name in bar(list(features), desc="probes", unit="feature",
                    show=show_progress):
        y = np.asarray(features[name], bool)
        row: dict[str, Any] = {"positives": int(y.sum()), "states": int(len(y))}
        if not _enough(y, max(min_positives, folds)):
            out[name] = row | {"skipped": "too few positive or negative states"}
            continue
        idx = _subsample(y, max_samples, rng)
        x_raw, x_core, yy = raw[idx], core[idx], y[idx]
        scores = {"lr_raw": probe_accuracy(x_raw, yy, "lr", folds, repeats, seed),
                  "lr_core": probe_accuracy(x_core, yy, "lr", folds, repeats, seed)}
        if mlp:
            scores["mlp_core"] = probe_accuracy(x_core, yy, "mlp", folds, repeats, seed)
        for k, s in scores.items():
            row[k] = {"mean": float(s.mean()), "std": float(s.std()), "scores": s}
        row["p_raw_vs_core"] = _p_value(scores["lr_raw"], scores["lr_core"])
        if mlp:
            row["p_lr_vs_mlp"] = _p_value(scores["lr_core"], scores["mlp_core"])
        out[name] = row
    return out


def future_probes(data: Dataset, horizons: Sequence[int], names: Sequence[str],
                  min_positives: int = 10, max_samples: int = 4000, seed: int = 0,
                  show_progress: bool = True) -> dict[int, dict[str, float]]:
    """LR on the internal state predicting each feature ``h`` steps ahead (mean balanced
    accuracy per horizon and feature; Figure 10E)."""
    rng = np.random.default_rng(seed)
    out: dict[int, dict[str, float]] = {}
    for h in bar(list(horizons), desc="horizons", unit="horizon",
                 show=show_progress):
        ok = data.valid[h]
        out[h] = {}
        for name in names:
            y = data.future[h][name][ok]
            if not _enough(y, max(min_positives, FOLDS)):
                continue
            idx = _subsample(y, max_samples, rng)
            out[h][name] = float(probe_accuracy(data.core[ok][idx], y[idx], "lr", FOLDS, 1,
                                                seed).mean())
    return out


def tsne_embeddings(data: Dataset, samples: int = 1500, seed: int = 0
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """2-d t-SNE (scikit-learn) of standardised raw observations and internal states of the
    same ``samples`` random states; returns both embeddings and the states' labels."""
    from sklearn.manifold import TSNE
    from sklearn.preprocessing import StandardScaler

    rng = np.random.default_rng(seed)
    idx = rng.permutation(len(data.labels))[:samples]
    perplexity = float(min(30.0, max(2.0, (len(idx) - 1) / 3.0)))

    def embed(x: np.ndarray) -> np.ndarray:
        x = StandardScaler().fit_transform(x[idx])
        return TSNE(2, perplexity=perplexity, init="pca", random_state=seed).fit_transform(x)

    return embed(data.raw), embed(data.core), data.labels[idx]


def plot_tsne(raw: np.ndarray, core: np.ndarray, labels: np.ndarray, path: Path,
              internal: str = "internal state") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5))
    cmap = plt.get_cmap("tab20")
    for ax, emb, title in ((axes[0], raw, "raw observations (5 frames)"),
                           (axes[1], core, internal)):
        for k, name in enumerate(LABELS):
            hit = labels == k
            if hit.any():
                ax.scatter(emb[hit, 0], emb[hit, 1], s=4, color=cmap(k), label=name)
        ax.set_title(f"t-SNE of {title}")
        ax.set_xticks([])
        ax.set_yticks([])
    axes[1].legend(fontsize=7, markerscale=3, loc="center left", bbox_to_anchor=(1.0, 0.5))
    return save_figure(fig, path)


def _cell(row: dict[str, Any], key: str) -> str:
    v = row.get(key)
    return "n/a" if v is None else f"{v['mean']:.2f} ± {v['std']:.2f}"


def write_knowledge(data: Dataset, probes: dict[str, dict[str, Any]],
                    future: dict[int, dict[str, float]], best: dict[str, UnitSelectivity],
                    figures: dict[str, Path], out_dir: str | Path, dt: float,
                    meta: dict[str, Any]) -> Path:
    rows = []
    for name, row in probes.items():
        p = row.get("p_lr_vs_mlp", float("nan"))
        rows.append([TITLES[name] + stars(p), f"{row['positives']}/{row['states']}",
                     _cell(row, "lr_raw"), _cell(row, "lr_core"), _cell(row, "mlp_core"),
                     f"{p:.3g}" if np.isfinite(p) else "n/a",
                     f"{row.get('p_raw_vs_core', float('nan')):.3g}"
                     if "p_raw_vs_core" in row else row.get("skipped", "")])
    frows = [[h, f"{h * dt:.2f}", len(v), f"{np.mean(list(v.values())):.3f}" if v else "n/a"]
             for h, v in future.items()]
    srows = [[TITLES[n], s.unit, f"{s.accuracy:.3f}", f"{'>' if s.above else '<'} "
              f"{s.threshold:.3g}"] for n, s in best.items()]
    games = int(data.game.max()) + 1 if len(data.game) else 0
    internal = meta.get("internal_state", "internal state")
    md = ["# Knowledge of the game state", "", *agent_line(meta),
          f"{len(data.labels)} states of the analysed players from {games} game(s); "
          f"internal state ({internal}) of {data.core.shape[1]} units, raw observation of "
          f"{data.raw.shape[1]} values ({FRAMES} frames). Balanced accuracy, mean ± std over "
          f"{FOLDS}-fold cross-validation repeated {REPEATS} times. Asterisks: two-sided "
          "paired t-test LR vs MLP on the internal state (*** p<.001, ** <.01, * <.05, . <.1); "
          "the last column compares LR on raw observations with LR on the internal state.", "",
          markdown_table(["Game feature", "positives", "LR on raw obs.", f"LR on {internal}",
                          f"MLP on {internal}", "p (LR vs MLP)", "p (raw vs internal)"], rows),
          "",
          "## Predicting future game features (LR on the internal state)", "",
          markdown_table(["horizon (steps)", "horizon (s)", "features", "mean accuracy"],
                         frows), "",
          "## Single-unit selectivity", "",
          markdown_table(["Game feature", "best unit", "held-out balanced accuracy",
                          "rule"], srows), ""]
    md += [f"![{title}]({path.name})\n" for title, path in figures.items()]
    label_counts = {LABELS[k]: int((data.labels == k).sum()) for k in range(len(LABELS))}
    return write_analysis(out_dir, "knowledge", "\n".join(md), {
        **meta, "states": len(data.labels), "probes": probes,
        "future": {str(h): v for h, v in future.items()},
        "selectivity": {n: vars(s) for n, s in best.items()}, "labels": label_counts})


def analyse(rollouts: Sequence[Rollout], out_dir: str | Path, horizons: Sequence[int] = (),
            features: Sequence[str] | None = None, mlp: bool = True, tsne_samples: int = 1500,
            max_samples: int = 4000, min_positives: int = 10, seed: int = 0,
            meta: dict[str, Any] | None = None, show_progress: bool = True) -> Path:
    """All knowledge analyses of ``rollouts`` into ``out_dir`` (``knowledge.md`` / ``.json``,
    ``knowledge_tsne.png``, ``knowledge_selectivity.png``)."""
    names = list(FEATURE_NAMES if features is None else features)
    unknown = sorted(set(names) - set(FEATURE_NAMES))
    if unknown:
        raise ValueError(f"unknown features {unknown}; known: {list(FEATURE_NAMES)}")
    data = build_dataset(rollouts, horizons)
    feats = {n: data.features[n] for n in names}
    probes = knowledge_probes(data.raw, data.core, feats, mlp, min_positives, max_samples,
                              seed=seed, show_progress=show_progress)
    future = future_probes(data, horizons, names, min_positives, max_samples, seed,
                           show_progress)
    best = {n: unit_selectivity(data.core, y, top=1, seed=seed)[0] for n, y in feats.items()
            if _enough(y, min_positives)}
    figures: dict[str, Path] = {}
    if tsne_samples > 0 and len(data.labels) > 10:
        emb = tsne_embeddings(data, tsne_samples, seed)
        figures["t-SNE coloured by the decision-tree labels"] = plot_tsne(
            *emb, figure_path(out_dir, "knowledge_tsne"),
            (meta or {}).get("internal_state", "internal state"))
    if best:
        top = sorted(best, key=lambda n: -best[n].accuracy)[:6]
        figures["Most selective units"] = plot_selectivity(
            data.core, feats, {n: best[n] for n in top},
            figure_path(out_dir, "knowledge_selectivity"), TITLES)
    dt = rollouts[0].recording.control_timestep if rollouts else 0.0
    return write_knowledge(data, probes, future, best, figures, out_dir, dt, meta or {})


def _run(args: argparse.Namespace) -> None:
    from baselines.analysis.agent import representation_label
    from baselines.analysis.rollout import agent_meta, make_env, open_agent, opponent_policies, play

    env = make_env(args)
    agent = open_agent(args.agent, env)
    internal = representation_label(agent)
    if internal == "none":
        raise SystemExit("knowledge: the agent exposes no internal state (no representation "
                         "and no recurrent state of arrays); the probes need one")
    opponents = opponent_policies(args.opponent, env, args.seed)
    rollouts = play(env, agent, args.games, args.seed, opponents)
    print(analyse(rollouts, args.out, args.horizons, args.features or None, not args.no_mlp,
                  args.tsne_samples, args.max_samples, seed=args.seed,
                  meta={**agent_meta(args), "opponent": args.opponent, "games": args.games,
                        "internal_state": internal}))


def register(subparsers: Any) -> None:
    """Adds the ``knowledge`` command."""
    from baselines.analysis.rollout import add_common_arguments

    p = subparsers.add_parser("knowledge",
                              help="game-feature probes, t-SNE and unit selectivity")
    add_common_arguments(p)
    p.add_argument("--games", type=int, default=8)
    p.add_argument("--opponent", default="self",
                   help="self (default), random, a BoxHead bot or an exported policy file")
    p.add_argument("--horizons", type=int, nargs="*", default=[10, 30, 100],
                   help="future-feature horizons in control steps")
    p.add_argument("--features", nargs="*", default=None, choices=FEATURE_NAMES,
                   help="probe only these features (default: all)")
    p.add_argument("--no-mlp", action="store_true", help="skip the MLP probe (faster)")
    p.add_argument("--tsne-samples", type=int, default=1500, help="0: no t-SNE")
    p.add_argument("--max-samples", type=int, default=4000,
                   help="states per probe (class ratio kept)")
    p.set_defaults(fn=_run)
