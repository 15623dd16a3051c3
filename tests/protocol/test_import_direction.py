"""The Python framing is a fixed runtime below the generated code, as in C (tests/firmware/
test_include_graph.py): cobs, crc, errors, framing (and any module added beside them, a compiled
COBS say) import nothing generated (messages, params) and nothing above (wire, version, the
package); the generated modules import only the runtime below them."""
from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "host" / "wmrfil" / "protocol"
RUNTIME = {"cobs", "crc", "errors", "framing"}  # at least these; every module not named below is runtime
GENERATED = {"messages", "params"}
ABOVE = {"wire", "version", "__init__"}
OUTSIDE_LEAVES = {"resources", "errors"}  # modules of wmrfil (outside this package) the runtime may use


def package_imports(source: str) -> set[str]:
    """The modules of this package (and anything else of wmrfil) a module's source imports."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1:
                if node.module:
                    out.add(node.module.split(".")[0])
                else:
                    out.update(alias.name for alias in node.names)  # from . import x
            elif node.level == 2 and (node.module or "") in OUTSIDE_LEAVES:
                continue  # wmrfil's project-files locator and error base import nothing of the protocol
            elif node.level > 1 or (node.module or "").startswith("wmrfil"):
                out.add("<wmrfil>")
        elif isinstance(node, ast.Import):
            out.update("<wmrfil>" for alias in node.names if alias.name.startswith("wmrfil"))
    return out


def layer_violations(modules: dict[str, str]) -> list[str]:
    bad = []
    for name, source in modules.items():
        if name in ABOVE:
            continue  # the layer above may import anything of the package
        forbidden = ABOVE | {"<wmrfil>"} | (set() if name in GENERATED else GENERATED)
        bad += [f"{name} imports {dep}" for dep in sorted(package_imports(source) & forbidden)]
    return bad


def test_the_check_catches_the_old_upward_import() -> None:
    assert layer_violations({"framing": "from .messages import MAX_PAYLOAD, MESSAGES\n"}) == ["framing imports messages"]
    assert layer_violations({"cobs": "from . import wire\n"}) == ["cobs imports wire"]
    assert layer_violations({"crc": "from wmrfil.protocol.params import PARAMS\n"}) == ["crc imports <wmrfil>"]
    assert layer_violations({"crc": "from ..link import Link\n"}) == ["crc imports <wmrfil>"]
    assert not layer_violations({"ccodec": "from ..resources import firmware_dir\n"})
    assert layer_violations({"params": "from .wire import encode_frame\n"}) == ["params imports wire"]
    assert not layer_violations({"messages": "from .errors import ProtocolError\nfrom .framing import FrameProtocol\n"})


def test_the_runtime_imports_nothing_above_it() -> None:
    modules = {p.stem: p.read_text() for p in PACKAGE.glob("*.py")}
    assert RUNTIME | GENERATED <= set(modules)
    assert not layer_violations(modules)
    # and the generated code does use the runtime (the direction is downward, not absent)
    assert "framing" in package_imports(modules["messages"])
