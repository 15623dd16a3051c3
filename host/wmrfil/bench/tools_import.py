"""Load a measuring script from tools/ (bench_sim.py, protocol_budget.py, bench_training.py) as a
module, so the bench reuses their functions instead of copying them."""
from __future__ import annotations

import importlib.util
import sys
from types import ModuleType

from ..resources import project_path
from .firmware_cost import BenchError


def load_tool(name: str) -> ModuleType:
    path = project_path("tools", f"{name}.py")
    if not path.exists():
        raise BenchError(f"{path} is missing (the bench reuses its measurements)")
    key = f"_wmr_tools_{name}"
    if key in sys.modules:
        return sys.modules[key]
    spec = importlib.util.spec_from_file_location(key, path)
    if spec is None or spec.loader is None:
        raise BenchError(f"{path} cannot be loaded as a module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[key] = module
    spec.loader.exec_module(module)
    return module
