"""Monte Carlo sweeps (`host-tool sweep SPEC.toml`): robot variations, paths, disturbances,
controllers and seeds from a TOML spec, run on Dask through the batched kernels (and a subset on the
emulated robot's firmware), results appended to a CSV as they arrive, resumable; docs/sweep.md."""
from .runner import SweepReport, run_sweep
from .spec import SpecError, SweepSpec, load_spec, parse_spec

__all__ = ["SpecError", "SweepReport", "SweepSpec", "load_spec", "parse_spec", "run_sweep"]
