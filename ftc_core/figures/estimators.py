"""The fault estimators side by side (beyond the paper): estimates and tracking errors after the default steps."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..compare import ESTIMATOR_COLORS, EstimatorRun
from .style import FIGSIZE, styled

ZOOM = (-0.1, 0.4)          # estimates: seconds around each step
ERROR_SPAN = (-0.2, 3.0)    # tracking errors: seconds around each step


def _steps(sim) -> list[tuple[int, float]]:
    """``(actuator, T_a)`` of the scenario's fault steps inside the record, in time order."""
    p = sim.params
    steps = [(i, p[f"ta{i + 1}"]) for i in (0, 1) if p[f"fa{i + 1}"] != 0 and sim.t[0] < p[f"ta{i + 1}"] < sim.t[-1]]
    return sorted(steps, key=lambda s: s[1])


@styled
def fig_estimators(runs: dict[str, EstimatorRun], ax: Sequence[Axes] | None = None) -> Figure:
    """Fault estimates (top) and tracking errors (bottom) of every estimator after each step fault.

    Parameters
    ----------
    runs : dict of EstimatorRun
        :func:`ftc_core.compare.estimator_runs` of one scenario (same loop, same noise).
    ax : sequence of Axes, optional
        Two per fault step (estimate, error), in the order estimate 1, estimate 2, error 1, error 2;
        a new figure if omitted.

    Returns
    -------
    Figure
    """
    first = next(iter(runs.values())).sim
    steps = _steps(first)
    if ax is None:
        fig = Figure(figsize=(FIGSIZE[0] * 1.3, FIGSIZE[1] * 1.3), layout="constrained")
        grid = fig.subplots(2, max(len(steps), 1), squeeze=False)
        axes = [*grid[0], *grid[1]]
    else:
        axes = list(ax)
        if len(axes) != 2 * len(steps):
            raise ValueError(f"ax must hold {2 * len(steps)} axes, got {len(axes)}")
        fig = axes[0].figure
    n = len(steps)
    for col, (i, ta) in enumerate(steps):
        top, bottom = axes[col], axes[n + col]
        fa = first.params[f"fa{i + 1}"]
        for name, run in runs.items():
            sim, style = run.sim, dict(color=ESTIMATOR_COLORS[name], label=name,
                                       linewidth=1.0 if name == "literal" else 1.8)
            near = (sim.t >= ta + ZOOM[0]) & (sim.t <= ta + ZOOM[1])
            top.plot(sim.t[near] - ta, sim.fault_estimate[near, i], **style)
            span = (sim.t >= ta + ERROR_SPAN[0]) & (sim.t <= ta + ERROR_SPAN[1])
            bottom.plot(sim.t[span] - ta, np.max(np.abs(sim.tracking_error[span]), axis=1), **style)
        near = (first.t >= ta + ZOOM[0]) & (first.t <= ta + ZOOM[1])
        top.plot(first.t[near] - ta, first.fault[near, i], color="black", linestyle="--", linewidth=2.5,
                 label="injected fault")
        lo, hi = sorted((0.0, fa))
        pad = 0.6 * abs(fa) if fa else 0.1
        top.set(xlim=ZOOM, ylim=(lo - pad, hi + pad), xlabel=rf"$t - T_{{a,{i + 1}}}$ [s]",
                ylabel=rf"$\hat f_{{a,{i + 1}}}$", title=rf"estimates of the step $F_{{a,{i + 1}}}$ = {fa:g}")
        bottom.set(xlim=ERROR_SPAN, yscale="log", ylim=(1e-4, 1.0), xlabel=rf"$t - T_{{a,{i + 1}}}$ [s]",
                   ylabel=r"$\max_j |F_j - F_j^*|$", title="tracking error (log scale)")
        top.axvline(0.0, color="0.35", linestyle=":", linewidth=2)
        bottom.axvline(0.0, color="0.35", linestyle=":", linewidth=2)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=len(runs) + 1, fontsize=14)
    p = first.params
    off = "; the literal form leaves the axes" if "literal" in runs else ""
    fig.suptitle(f"The estimators in the same closed loop on the same noise (±{p['noise']:g}, seed {p['seed']}){off}")
    return fig
