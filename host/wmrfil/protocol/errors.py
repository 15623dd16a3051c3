"""The one exception the protocol codec raises."""


class ProtocolError(ValueError):
    """Bad input to or from the wire codec; the message names the problem."""
