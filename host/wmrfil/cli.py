"""host-tool: a thin command line over the wmrfil library."""
import sys


def main(argv: list[str] | None = None) -> int:
    print("host-tool: not yet", file=sys.stderr)
    return 2
