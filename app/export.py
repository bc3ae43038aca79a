"""CSV export of a run at full resolution."""
from __future__ import annotations

import io

import numpy as np

from .compute import Result
from .words import badge_text, disagreement, timeline_rows, verdict_words


def run_table(result: Result) -> tuple[list[str], np.ndarray]:
    """Column names and the ``(n, k)`` table of the shown run (and the original plan's inputs)."""
    sim = result.sim
    n = len(sim.t)
    original = sim.reference_original if result.replanned else sim.reference
    cols = {"t": sim.t, "x1": sim.x[:, 0], "x2": sim.x[:, 1], "x3": sim.x[:, 2],
            "y1": sim.y[:, 0], "y2": sim.y[:, 1], "y3": sim.y[:, 2],
            "F1_ref": sim.reference[:, 0], "F2_ref": sim.reference[:, 1],
            "F1_ref_original": original[:, 0], "F2_ref_original": original[:, 1],
            "u1": sim.u[:, 0], "u2": sim.u[:, 1], "u1_free": sim.u_free[:, 0], "u2_free": sim.u_free[:, 1],
            "u1_nominal": sim.u_nominal[:, 0], "u2_nominal": sim.u_nominal[:, 1],
            "fa1": sim.fault[:, 0], "fa2": sim.fault[:, 1],
            "fa1_hat": sim.fault_estimate[:, 0], "fa2_hat": sim.fault_estimate[:, 1]}
    if result.replanned:
        base = result.unadapted
        for i in (0, 1):
            col = np.full(n, np.nan)
            col[: len(base.t)] = base.u_free[:, i]
            cols[f"u{i + 1}_free_original_plan"] = col
    return list(cols), np.column_stack(list(cols.values()))


def run_csv(result: Result) -> io.StringIO:
    """The run as CSV; leading ``#`` lines record the scenario, the classification, every fault
    event, the observed outcome and what the page says of them."""
    names, table = run_table(result)
    c, o = result.classification, result.outcome
    buf = io.StringIO()
    for k, v in result.values.items():
        buf.write(f"# {k} = {v}\n")
    buf.write(f"# fault_class = {c.fault_class}\n# plan_feasible = {c.plan_feasible}\n"
              f"# T_min_fault_free = {c.T_min_fault_free}\n# T_min = {c.T_min}\n# replanned = {result.replanned}\n")
    for r in timeline_rows(result):
        buf.write(f"# event {r['event']}: t_d = {r['t_d']:.4f}, t_r = {r['t_r']:.4f}, "
                  f"Fa_hat = ({r['Fa_hat'][0]:.4f}, {r['Fa_hat'][1]:.4f}), class = {r['class']}, "
                  f"action = {r['action']}{', decisive' if r['decisive'] else ''}\n")
    sim = result.sim
    buf.write(f"# status = {sim.status}\n" + (f"# diverged_at = {sim.diverged_at}\n# reason = {sim.reason}\n"
                                              if sim.diverged_at is not None else ""))
    buf.write(f"# verdict = {o.verdict}\n# saturated_share = {o.saturated_share}\n# final_error = {o.final_error}\n"
              f"# outcome = {o.reason}\n# badge = {badge_text(result)} | {verdict_words(result)}\n")
    note = disagreement(result)
    if note:
        buf.write(f"# disagreement = {note}\n")
    buf.write(",".join(names) + "\n")
    np.savetxt(buf, table, delimiter=",", fmt="%.9g")
    buf.seek(0)
    return buf
