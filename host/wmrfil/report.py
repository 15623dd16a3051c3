"""Text tables: the metrics of runs, and the layout of the paper's tables 3 and 4."""
from __future__ import annotations

import math
from typing import Sequence

from .experiments import CaseResult
from .metrics import TrackingMetrics


def _fmt(value: float, digits: int = 3) -> str:
    if isinstance(value, float) and math.isinf(value):
        return "never"
    return f"{value:.{digits}f}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows)]
    line = lambda cells: "  ".join(str(c).rjust(w) if i else str(c).ljust(w) for i, (c, w) in enumerate(zip(cells, widths)))  # noqa: E731
    return "\n".join([line(header), line(["-" * w for w in widths]), *(line(r) for r in rows)])


def metrics_table(cases: Sequence[CaseResult]) -> str:
    return metrics_table_rows([(c.controller, c.trajectory, c.metrics) for c in cases])


def metrics_table_rows(rows_in: Sequence[tuple[str, str, TrackingMetrics]]) -> str:
    """The metrics of runs given as (controller, trajectory, metrics)."""
    header = ["controller", "trajectory", "IAE", "ISE", "MAE", "effort", "final [m]", "max [m]"]
    rows = [[c, t, _fmt(m.iae), _fmt(m.ise), _fmt(m.mae), _fmt(m.control_effort, 2), _fmt(m.final_error_m, 4),
             _fmt(m.max_error_m)] for c, t, m in rows_in]
    out = _table(header, rows)
    steps = [(c, m) for c, _, m in rows_in if m.steps]
    if steps:
        out += "\n\n" + _table(["controller", "step at [s]", "overshoot [%]", "settling [s]", "oscillates"],
                               [[c, _fmt(s.at_s, 0), _fmt(s.overshoot_pct, 1), _fmt(s.settling_time_s, 2),
                                 "yes" if s.oscillates else "no"] for c, m in steps for s in m.steps])
    return out


def paper_tables(cases: Sequence[CaseResult]) -> str:
    """Table 3 (transient response to each step change) and table 4 (per path: IAE ISE MAE effort)."""
    controllers = list(dict.fromkeys(c.controller for c in cases))
    parts: list[str] = []
    step_cases = {c.controller: c for c in cases if c.metrics.steps}
    if step_cases:
        n_steps = max(len(c.metrics.steps) for c in step_cases.values())
        for i in range(n_steps):
            ctrl = [k for k in controllers if k in step_cases and len(step_cases[k].metrics.steps) > i]
            resp = [step_cases[k].metrics.steps[i] for k in ctrl]
            parts.append(f"TABLE 3 ({'ab'[i] if i < 2 else i}) step change {i + 1} (t = {resp[0].at_s:g} s)\n" + _table(
                ["parameter", *ctrl],
                [["peak overshoot [%]", *(_fmt(r.overshoot_pct, 1) for r in resp)],
                 ["settling time [s]", *(_fmt(r.settling_time_s, 2) for r in resp)],
                 ["oscillations", *("yes" if r.oscillates else "no" for r in resp)]]))
    for traj in dict.fromkeys(c.trajectory for c in cases):
        rows = [[c.controller, _fmt(c.metrics.iae), _fmt(c.metrics.ise), _fmt(c.metrics.mae),
                 _fmt(c.metrics.control_effort)] for c in cases if c.trajectory == traj]
        parts.append(f"TABLE 4 {traj}\n" + _table(["controller", "IAE", "ISE", "MAE", "total control effort"], rows))
    return "\n\n".join(parts)
