#!/usr/bin/env python3
"""Write firmware/generated/mrac_constants.h from MracDesign.constants() with the default MracGains
(the compile-time defaults of firmware/core/mrac.c), and proposed_options.h with the paper's
options (ProposedOptions.paper()). `--check`: exit 1 if a committed file is stale.

    PYTHONPATH=host python3 tools/gen_mrac_header.py [--out PATH] [--check]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))

from wmrfil.controllers.mrac import MracDesign  # noqa: E402
from wmrfil.controllers.proposed import ProposedOptions  # noqa: E402
from wmrfil.learn.export import MRAC_HEADER, OPTIONS_HEADER, mrac_header, proposed_options_header  # noqa: E402
from wmrfil.protocol.messages import CONTROL_PERIOD_S, CONTROL_PERIODS_MS  # noqa: E402
from wmrfil.resources import generated_header  # noqa: E402



def render() -> str:
    design = MracDesign.from_gains()
    # the firmware discretises the update at its own Ts (WMR_CONTROL_PERIOD_S, passed to wmr_mrac_step):
    # the reference model must be stable at every period a firmware may be built with
    for period_ms in CONTROL_PERIODS_MS:
        design.check_discrete_stability(period_ms / 1000)
    # the firmware's PROPOSED runs the paper's configuration (agreement.SIM_NAME)
    exact = ProposedOptions.paper().exact_feedforward
    return mrac_header({**design.constants(CONTROL_PERIOD_S), "exact_feedforward": exact})


def render_options() -> str:
    paper = ProposedOptions.paper()
    return proposed_options_header(paper.law_hedge, paper.dead_zone_m, paper.exact_feedforward,
                                   "tools/gen_mrac_header.py (ProposedOptions.paper())")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=generated_header(MRAC_HEADER))
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args()
    stale = 0
    for out, text in ((args.out, render()), (args.out.parent / OPTIONS_HEADER, render_options())):
        if args.check:
            current = out.read_text() if out.is_file() else ""
            if current != text:
                print(f"{out} is stale: run tools/gen_mrac_header.py", file=sys.stderr)
                stale = 1
            else:
                print(f"{out} is up to date")
            continue
        out.write_text(text)
        print(f"wrote {out}")
    return stale


if __name__ == "__main__":
    sys.exit(main())
