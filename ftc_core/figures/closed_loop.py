"""Figs. 1-3: the fault-tolerant closed loop (faults, controls, outputs)."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..simulation import Simulation
from .style import COLORS, LIMIT, REFERENCE, axes_for, mark_faults, moving_mean, styled


@styled
def fig_faults(sim: Simulation, ax: Axes | None = None) -> Figure:
    """Fig. 1: injected step faults ``f_a,1, f_a,2`` (6) and their estimates (10), (11).

    Parameters
    ----------
    sim : Simulation
        A closed-loop run.
    ax : Axes, optional
        Axes to draw on; a new figure if omitted.

    Returns
    -------
    Figure
    """
    fig, (ax,) = axes_for(ax, 1)
    for i, c in enumerate(COLORS):
        ax.plot(sim.t, sim.fault_estimate[:, i], color=c["dark"], linewidth=1.2,
                label=rf"estimate $\hat f_{{a,{i + 1}}}$")
    for i in range(2):
        ax.plot(sim.t, sim.fault[:, i], color="black", linestyle="--", linewidth=2.5,
                label="injected $f_{a,1}$, $f_{a,2}$" if i == 0 else None)
    mark_faults(ax, sim, label=True)
    T_win = sim.params.get("T_win", 0.1)
    lo, hi = float(np.min(sim.fault)), float(np.max(sim.fault))
    span = max(hi - lo, 0.1)
    ax.set(xlabel="time $t$ [s]", ylabel="actuator fault [input units]", xlim=(sim.t[0], sim.t[-1]),
           ylim=(lo - 0.5 * span, hi + 1.2 * span),
           title=f"Step faults are identified within one window $T_{{win}}$ = {T_win:g} s")
    ax.legend(loc="lower left", ncol=3)
    ta1 = sim.params.get("ta1")
    if ta1 is not None and sim.t[0] < ta1 < sim.t[-1] - 3 * T_win:      # zoom on the first step
        ins = ax.inset_axes([0.56, 0.68, 0.42, 0.25])
        m = (sim.t >= ta1 - T_win) & (sim.t <= ta1 + 3 * T_win)
        ins.axvspan(0, T_win, color="0.88", zorder=0)
        ins.plot(sim.t[m] - ta1, sim.fault_estimate[m, 0], color=COLORS[0]["dark"], linewidth=2)
        ins.plot(sim.t[m] - ta1, sim.fault[m, 0], color="black", linestyle="--", linewidth=2)
        ins.text(0.65 * T_win, 0.15 * sim.params.get("fa1", 0.0), "one\nwindow", ha="center", va="center",
                 fontsize=12, color="0.3")
        ins.set_title(r"zoom on the first step: $t - T_{a,1}$ [s]", fontsize=13)
        ins.tick_params(labelsize=12)
    return fig


@styled
def fig_controls(sim: Simulation, ax: Sequence[Axes] | None = None) -> Figure:
    """Fig. 2: nominal controls ``u_i*`` (7), (8) and free controls ``u_i'`` (15), with ``+-S_i`` dashed.

    The free controls are drawn raw (light) and as a centred mean over one
    estimation window (dark), which shows the shift by ``-f_hat_a`` through the noise.

    Parameters
    ----------
    sim : Simulation
        A closed-loop run.
    ax : sequence of two Axes, optional
        Axes for ``u1`` and ``u2``; a new figure if omitted.

    Returns
    -------
    Figure
    """
    fig, axes = axes_for(ax, 2)
    n_win = int(round(sim.params.get("T_win", 0.1) / sim.params.get("Ts", 1e-3)))
    for i, a in enumerate(axes):
        k = i + 1
        a.plot(sim.t, sim.u_free[:, i], color=COLORS[0]["light"], linewidth=0.8, label="free control $u'$")
        a.plot(sim.t, moving_mean(sim.u_free[:, i], n_win), color=COLORS[0]["dark"], linewidth=2,
               label=f"$u'$ averaged over {n_win * sim.params.get('Ts', 1e-3):g} s")
        a.plot(sim.t, sim.u_nominal[:, i], **REFERENCE, label="reference control $u^*$")
        S = sim.params.get(f"S{k}")
        if S is not None:
            a.axhline(S, **LIMIT, label=r"saturation limits $\pm S$")
            a.axhline(-S, **LIMIT)
            a.set_ylim(-1.35 * S, 1.35 * S)
            for sign in (1, -1):
                a.text(sim.t[-1], sign * S, f"${'+' if sign > 0 else '-'}S_{k} = {sign * S:g}$ ",
                       ha="right", va="bottom" if sign > 0 else "top", color=LIMIT["color"], fontsize=14)
        a.set_ylabel(rf"$u_{k}$")
        mark_faults(a, sim, label=i == 0)
    axes[-1].set(xlabel="time $t$ [s]", xlim=(sim.t[0], sim.t[-1]))
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize=14)
    limits = [sim.params.get(f"S{k}", np.inf) for k in (1, 2)]
    cut = int(np.count_nonzero(np.any(np.abs(sim.u_free) >= limits, axis=1)))
    fig.suptitle(rf"After each fault $u'$ is $u^*$ shifted by $-\hat f_a$ (saturated in {cut} of "
                 rf"{len(sim.t)} samples)")
    return fig


@styled
def fig_outputs(sim: Simulation, ax: Sequence[Axes] | None = None) -> Figure:
    """Fig. 3: reference trajectories ``F1*, F2*`` (9) and the measured and true flat outputs.

    A third panel shows the tracking errors ``F_i - F_i*`` on their own scale.

    Parameters
    ----------
    sim : Simulation
        A closed-loop run.
    ax : sequence of three Axes, optional
        Axes for ``F1``, ``F2`` and the errors; a new figure if omitted.

    Returns
    -------
    Figure
    """
    fig, axes = axes_for(ax, 3, heights=(2.0, 2.0, 1.4))
    measured, err = sim.y[:, [0, 2]], sim.tracking_error
    e_max = float(np.max(np.abs(err))) if len(err) else 0.0
    for i, a in enumerate(axes[:2]):
        k = i + 1
        a.plot(sim.t, measured[:, i], color=COLORS[0]["light"], linewidth=1, label="measured (noisy)")
        a.plot(sim.t, sim.outputs[:, i], color=COLORS[0]["dark"], linewidth=3, label="true output $F$")
        a.plot(sim.t, sim.reference[:, i], color="black", linestyle="--", linewidth=2.5, label="reference $F^*$")
        mark_faults(a, sim, label=i == 0)
        a.set_ylabel(rf"$F_{k}$ [rad/s]")
        lo, hi = float(np.min(sim.reference[:, i])), float(np.max(sim.reference[:, i]))
        span = max(hi - lo, 0.1)
        a.set_ylim(lo - 0.15 * span, hi + 0.15 * span)
    e_ax = axes[2]
    for i, c in enumerate(COLORS):
        e_ax.plot(sim.t, err[:, i], color=c["dark"], linewidth=1.5, label=rf"$F_{i + 1} - F^*_{i + 1}$")
    mark_faults(e_ax, sim, label=False)
    e_ax.set_ylabel("error [rad/s]")
    e_ax.legend(loc="upper right", ncol=2, fontsize=13)
    lim = 1.6 * max(e_max, 1e-3)
    e_ax.set(ylim=(-lim, lim), xlabel="time $t$ [s]", xlim=(sim.t[0], sim.t[-1]))
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=14)
    fig.suptitle(f"Outputs stay on the references through both faults (max $|F - F^*|$ = {e_max:.2f})")
    return fig


