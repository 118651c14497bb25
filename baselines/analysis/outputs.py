"""Writing one analysis into a match-report folder: ``NAME.md``, ``NAME.json`` and PNGs.

The knowledge analyses (``cpd``, ``probe``, ``knowledge``, ``prior-kl``) write next to the
match report's ``report.md`` / ``statistics.json`` / figures, each under its own name, so
one folder can hold a match report and all analyses of the same agent.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from baselines.common.files import atomic_path, jsonable, write_json


def write_analysis(out_dir: str | Path, name: str, markdown: str, data: Mapping[str, Any]
                   ) -> Path:
    """Writes ``out_dir/NAME.md`` and ``out_dir/NAME.json`` (non-finite numbers as null)
    atomically; returns the Markdown path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / f"{name}.json", jsonable(data, nonfinite_as_null=True), indent=2)
    with atomic_path(out / f"{name}.md") as tmp:
        tmp.write_text(markdown)
    return out / f"{name}.md"


def figure_path(out_dir: str | Path, name: str) -> Path:
    """Where an analysis figure goes (created folder)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return out / f"{name}.png"


def save_figure(fig: Any, path: Path) -> Path:
    """Saves a matplotlib figure atomically and closes it."""
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    plt.close(fig)
    return path


def agent_line(meta: Mapping[str, Any]) -> list[str]:
    """The Markdown line naming the analysed agent (``meta["agent_label"]``), if known."""
    label = meta.get("agent_label") or meta.get("agent")
    return [f"Agent: `{label}`.", ""] if label else []


def markdown_table(header: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def bar(iterable: Any = None, show: bool = True, **kwargs: Any) -> Any:
    """``baselines.common.progress.progress`` that ``show=False`` turns off (and that
    otherwise leaves ``HUMANOID_FOOTBALL_PROGRESS`` in charge)."""
    from baselines.common.progress import progress

    if not show:
        kwargs["disable"] = True
    return progress(iterable, **kwargs)
