"""CSV export of a run at full resolution."""
from __future__ import annotations

import io

import numpy as np

from app.state import Result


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
    """The run as CSV; leading ``#`` lines record the scenario and the classification."""
    names, table = run_table(result)
    c = result.classification
    buf = io.StringIO()
    for k, v in result.values.items():
        buf.write(f"# {k} = {v}\n")
    buf.write(f"# fault_class = {c.fault_class}\n# T_min = {c.T_min}\n# replanned = {result.replanned}\n")
    buf.write(",".join(names) + "\n")
    np.savetxt(buf, table, delimiter=",", fmt="%.9g")
    buf.seek(0)
    return buf
