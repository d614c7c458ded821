"""PNG plots with matplotlib (Agg: no display needed)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from . import util  # noqa: E402


def _save(fig, path):
    import os
    import tempfile
    d = os.path.dirname(path) or "."
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".partial-", suffix=".png", dir=d)
    os.close(fd)
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)


def errorbar_panels(path, x, series, xlabel, title):
    """series: list of (label, means, stds). One panel per series, sharing x."""
    fig, axes = plt.subplots(1, len(series), figsize=(4.2 * len(series), 3.4))
    if len(series) == 1:
        axes = [axes]
    for ax, (label, means, stds) in zip(axes, series):
        ax.errorbar(x, means, yerr=stds, marker="o", capsize=4)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    _save(fig, path)


def grouped_bars(path, groups, labels, values, ylabel, title):
    """values[g][l]: bar heights; None is drawn as a gap."""
    import numpy as np
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(groups), 3.4))
    w = 0.8 / max(1, len(labels))
    for j, lab in enumerate(labels):
        xs = np.arange(len(groups)) + j * w
        ys = [values[g][j] if values[g][j] is not None else 0 for g in range(len(groups))]
        ax.bar(xs, ys, w, label=lab)
    ax.set_xticks(np.arange(len(groups)) + w * (len(labels) - 1) / 2)
    ax.set_xticklabels(groups)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(title)
    _save(fig, path)


def trends(path, dates, series, title):
    """series: dict label -> list of values (None allowed), one per date."""
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for label, vals in series.items():
        pts = [(i, v) for i, v in enumerate(vals) if v is not None]
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label)
    ax.set_xticks(range(len(dates)))
    ax.set_xticklabels(dates, rotation=45, ha="right", fontsize=7)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title)
    _save(fig, path)
