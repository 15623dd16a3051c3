#!/usr/bin/env python3
"""Write firmware/generated/mrac_constants.h from MracDesign.constants() with the default MracGains
(the compile-time defaults of firmware/core/mrac.c). `--check`: exit 1 if the committed file is stale.

    PYTHONPATH=host python3 tools/gen_mrac_header.py [--out PATH] [--check]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))

from wmrfil.controllers.mrac import MracDesign  # noqa: E402
from wmrfil.controllers.proposed import ProposedOptions  # noqa: E402
from wmrfil.learn.export import MRAC_HEADER, mrac_header  # noqa: E402
from wmrfil.protocol.messages import CONTROL_PERIOD_S  # noqa: E402
from wmrfil.resources import generated_header  # noqa: E402



def render() -> str:
    design = MracDesign.from_gains()
    design.check_discrete_stability(CONTROL_PERIOD_S)
    # the firmware's PROPOSED runs the paper's configuration (agreement.SIM_NAME)
    exact = ProposedOptions.paper().exact_feedforward
    return mrac_header({**design.constants(CONTROL_PERIOD_S), "exact_feedforward": exact})


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=generated_header(MRAC_HEADER))
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args()
    text = render()
    if args.check:
        current = args.out.read_text() if args.out.is_file() else ""
        if current != text:
            print(f"{args.out} is stale: run tools/gen_mrac_header.py", file=sys.stderr)
            return 1
        print(f"{args.out} is up to date")
        return 0
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
