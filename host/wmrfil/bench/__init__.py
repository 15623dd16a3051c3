"""`host-tool bench`: one table of measured performance figures (issue 8).

Each figure is measured when the bench runs (the training time is the one recorded when the
committed model was trained); figures short of a target are marked NOT met; nothing here asserts
timing. docs/bench.md says how each figure is measured.
"""
from .runner import BenchConfig, run_bench
from .table import BenchTable, Figure

__all__ = ["BenchConfig", "BenchTable", "Figure", "run_bench"]
