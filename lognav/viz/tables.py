"""Figures of the paper's tables: ours beside the paper's, with intervals."""

from __future__ import annotations

import numpy as np

from .topdown import save_figure

TASK_TITLES = {"objectnav": "ObjectNav", "instancenav_text": "InstanceNav (text)", "instancenav_image": "InstanceNav (image)"}


def plot_sim_table(rows: list[dict], metric: str = "spl", suite: str = "all", path=None, provenance: dict | None = None):
    """Grouped bars of ``metric`` (``"sr"`` or ``"spl"``) per method, one panel per task: ours
    (``suite``, with the 95% interval) as bars, the paper's (``cited`` rows) as black ticks.

    Parameters
    ----------
    rows : list of dict
        :func:`lognav.eval.tables.summary_rows` plus :func:`~lognav.eval.tables.cited_rows`.
    metric : str
    suite : str
    path : path, optional
        Also saved there (PNG, atomically).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    ours = [r for r in rows if not r["cited"] and r["suite"] == suite]
    paper = {(r["method"], r["task"]): r for r in rows if r["cited"]}
    tasks = [t for t in TASK_TITLES if any(r["task"] == t for r in ours)]
    methods = list(dict.fromkeys(r["method"] for r in ours))
    fig, axes = plt.subplots(1, max(len(tasks), 1), figsize=(4.2 * max(len(tasks), 1), 3.4), sharey=True, squeeze=False)
    for ax, task in zip(axes[0], tasks):
        x = np.arange(len(methods))
        mine = {r["method"]: r for r in ours if r["task"] == task}
        for i, m in enumerate(methods):
            r = mine.get(m)
            if r is not None:
                lo, hi = r[f"{metric}_lo"], r[f"{metric}_hi"]
                ax.bar(i, r[metric], color="#3b75af" if m.startswith("lognav") else "#9bb8d3")
                ax.errorbar(i, r[metric], yerr=[[r[metric] - lo], [hi - r[metric]]], color="black", lw=0.8, capsize=2)
            p = paper.get((m, task))
            if p is not None:
                ax.plot([i - 0.4, i + 0.4], [p[metric]] * 2, color="black", lw=2.0)
        ax.set_xticks(x, methods, rotation=45, ha="right", fontsize=8)
        ax.set_title(TASK_TITLES[task], fontsize=10)
        ax.set_ylim(0, 1)
    axes[0][0].set_ylabel(f"{metric.upper()} (bars: ours, 95% interval; black line: paper, MP3D)", fontsize=8)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, provenance=provenance)
    return fig


def plot_distance_ablation(rows: list[dict], metric: str = "spl", path=None, provenance: dict | None = None):
    """``metric`` against start-goal distance, a line per method with its 95% band (Fig. ``ablation2``).

    Parameters
    ----------
    rows : list of dict
        :func:`lognav.eval.tables.distance_rows`.
    metric : str
        ``"spl"`` or ``"sr"``.
    path : path, optional
        Also saved there (PNG, atomically).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.0, 3.4))
    labels = {"lognav": "LOG-Nav", "lognav_no_global": "w/o global planning"}
    for method in dict.fromkeys(r["method"] for r in rows):
        mine = sorted((r for r in rows if r["method"] == method), key=lambda r: r["lo_m"])
        x = [r["lo_m"] + ((r["hi_m"] - r["lo_m"]) / 2 if r["hi_m"] is not None else 1.5) for r in mine]
        y = [r[metric] for r in mine]
        line, = ax.plot(x, y, marker="o", label=f"{labels.get(method, method)}")
        ax.fill_between(x, [r[f"{metric}_lo"] for r in mine], [r[f"{metric}_hi"] for r in mine],
                        color=line.get_color(), alpha=0.15)
    ax.set_xlabel("start-goal geodesic distance [m] (bin centres)")
    ax.set_ylabel(f"{metric.upper()} (95% band)")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, provenance=provenance)
    return fig


def _fraction(count) -> float:
    """``"7/10"`` or ``[7, 10]`` -> 0.7."""
    k, n = (count.split("/") if isinstance(count, str) else count)
    return int(k) / int(n)


def plot_real_table(rows: list[dict], paper: list[dict], path=None, provenance: dict | None = None):
    """SR per row of Table ``exp_real``: ours (bars) and the paper's (black lines).

    Parameters
    ----------
    rows : list of dict
        :func:`lognav.eval.robot_tables.real_rows`.
    paper : list of dict
        The paper's rows (``artifact("exp_real")["rows"]``), in the same order.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 3.2))
    for i, (r, p) in enumerate(zip(rows, paper)):
        ax.bar(i, _fraction(r["sr"]), color="#3b75af")
        ax.plot([i - 0.4, i + 0.4], [_fraction(p["sr"])] * 2, color="black", lw=2.0)
    ax.set_xticks(range(len(rows)), [f"{r['target']} ({r['goal']})\n{r['obstacles']} obst." for r in rows], fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("SR (bars: ours, simulated; line: paper, real robot)", fontsize=8)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, provenance=provenance)
    return fig


def plot_local_ablation(rows: list[dict], paper: list[dict], path=None, provenance: dict | None = None):
    """SR and time against obstacles, with and without local planning (Table ``ablation3``): ours
    solid, the paper's dashed.

    Parameters
    ----------
    rows : list of dict
        :func:`lognav.eval.robot_tables.local_rows`.
    paper : list of dict
        The paper's rows (``artifact("ablation3")["rows"]``) by obstacle count.
    """
    import matplotlib.pyplot as plt

    fig, (ax_sr, ax_t) = plt.subplots(1, 2, figsize=(8.0, 3.2))
    for label, title, color in (("lognav", "LOG-Nav", "#3b75af"), ("without_local_planning", "w/o local planning", "#d0743c")):
        x = [r["obstacles"] for r in rows]
        ax_sr.plot(x, [_fraction(r[f"{label}_sr"]) if r[f"{label}_sr"] else np.nan for r in rows], "-o", color=color,
                   label=f"{title} (ours)")
        ax_sr.plot([p["obstacles"] for p in paper], [_fraction(p[label]["sr"]) for p in paper], "--", color=color,
                   label=f"{title} (paper)")
        ax_t.plot(x, [r[f"{label}_time_s"] if r[f"{label}_time_s"] is not None else np.nan for r in rows], "-o",
                  color=color)
        ax_t.plot([p["obstacles"] for p in paper], [p[label]["time_cost_s"] for p in paper], "--", color=color)
    ax_sr.set_xlabel("obstacles placed after mapping")
    ax_sr.set_ylabel("SR")
    ax_sr.set_ylim(0, 1.05)
    ax_sr.legend(fontsize=7)
    ax_t.set_xlabel("obstacles placed after mapping")
    ax_t.set_ylabel("time of the successful runs [s]")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, provenance=provenance)
    return fig


def plot_task_runs(rows: list[dict], path=None, provenance: dict | None = None):
    """SPL@n against n, a line per method (solid: keeps its map; dashed: starts every task afresh).

    Parameters
    ----------
    rows : list of dict
        :func:`lognav.eval.task_runs.spl_at`.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.0, 3.4))
    for r in rows:
        ns = sorted(int(k.split("@")[1]) for k in r if k.startswith("spl@"))
        ax.plot(ns, [r[f"spl@{n}"] for n in ns], "-o" if r["keeps_map"] else "--o", label=r["method"])
    ax.set_xlabel("tasks in the house (n)")
    ax.set_ylabel("SPL@n (mean over tasks 1..n)")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=7)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, provenance=provenance)
    return fig


__all__ = ["plot_distance_ablation", "plot_local_ablation", "plot_real_table", "plot_sim_table", "plot_task_runs"]
