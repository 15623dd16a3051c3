"""The base of the errors the library raises for things the user can fix (port, file, robot)."""


class WmrError(Exception):
    """A problem the message explains in one line; `host-tool` prints it and exits with status 2."""


class InputError(WmrError, ValueError):
    """Bad input the user gave (a name, a number, a file's contents); a ValueError too, so code
    that validates with ValueError keeps working."""
