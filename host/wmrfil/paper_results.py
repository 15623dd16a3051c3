"""The paper's published results (tables 3 and 4), the figures every comparison prints in brackets.

PAPER_TABLE4[(path, controller)] = (IAE, ISE, MAE, total control effort); PAPER_TABLE3[controller] =
[(overshoot %, settling s, oscillates) at the first and the second step]. "proposed" is the paper's
controller; the paper has no PID column and no step row in table 4.
"""
from __future__ import annotations

PAPER_TABLE4: dict[tuple[str, str], tuple[float, float, float, float]] = {
    ("circle", "kinematic"): (4.73, 7.51, 0.42, 15.674), ("circle", "adaptive"): (3.64, 5.28, 0.35, 12.324),
    ("circle", "proposed"): (2.21, 4.72, 0.25, 10.996), ("lemniscate", "kinematic"): (4.9, 8.2, 0.48, 34.981),
    ("lemniscate", "adaptive"): (3.8, 7.5, 0.39, 29.782), ("lemniscate", "proposed"): (3.1, 6.2, 0.32, 24.672),
    ("line", "kinematic"): (2.4, 3.9, 0.31, 15.721), ("line", "adaptive"): (2.1, 3.5, 0.21, 14.532),
    ("line", "proposed"): (1.5, 3.2, 0.18, 12.342)}
PAPER_TABLE3: dict[str, list[tuple[float, float, str]]] = {
    "kinematic": [(11.4, 22.5, "yes"), (11.1, 15.53, "yes")], "adaptive": [(9.1, 21.4, "yes"), (10.2, 15.12, "yes")],
    "proposed": [(6.3, 9.5, "no"), (5.4, 7.93, "no")]}


def paper_name(controller: str) -> str:
    """The paper's column a controller of ours is compared with (proposed and proposed-paper: its controller)."""
    return "proposed" if controller.startswith("proposed") else controller
