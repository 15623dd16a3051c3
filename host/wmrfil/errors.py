"""The base of the errors the library raises for things the user can fix (port, file, robot)."""


class WmrError(Exception):
    """A problem the message explains in one line; `host-tool` prints it and exits with status 2."""
