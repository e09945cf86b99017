"""Errors raised when a user file (genome, design, catalogue) is malformed."""


class FormatError(ValueError):
    """A document does not follow its format; the message names the problem."""
