"""A continued run, training or campaign keeps its configuration: :func:`check_kept`
refuses values given again that differ from the stored ones (:class:`KeptConfigError`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


class KeptConfigError(ValueError):
    """A value given for a continued run, training or campaign that differs from its
    stored configuration's.

    Attributes:
        field: the configuration field.
        value: the value given.
        stored: the stored configuration's value.
        reason: the message after the field and value (``the run was started with X, and
            a resumed run keeps its configuration``).
    """

    def __init__(self, field: str, value: Any, stored: Any, reason: str) -> None:
        super().__init__(f"{field}={value!r}: {reason}")
        self.field, self.value, self.stored, self.reason = field, value, stored, reason


def changed_field(given: Mapping[str, Any], stored: object) -> str | None:
    """The first field (in the order of ``given``) whose given value differs from the
    stored configuration's.

    Args:
        given: values by field name.
        stored: the stored configuration (its attributes are the fields).

    Returns:
        the field's name, or None when every value given is the stored one.
    """
    return next((name for name, value in given.items() if value != getattr(stored, name)),
                None)


def check_kept(given: Mapping[str, Any], stored: object, what: str, *,
               continued: str = "resumed") -> None:
    """Refuse values that differ from a stored configuration: a continued run, training or
    campaign keeps its own.

    Args:
        given: the values given, by field name.
        stored: the stored configuration (its attributes are the fields).
        what: what was started (``run``, ``training``, ``campaign``).
        continued: how the message says it goes on (``resumed``, ``continued``).

    Raises:
        KeptConfigError: naming the first field whose value differs (:func:`changed_field`).
    """
    name = changed_field(given, stored)
    if name is not None:
        stored_value = getattr(stored, name)
        shown = (",".join(map(str, stored_value)) or "none"
                 if isinstance(stored_value, tuple) else stored_value)  # as an option's text
        raise KeptConfigError(name, given[name], stored_value,
                              f"the {what} was started with {shown}, and a "
                              f"{continued} {what} keeps its configuration")
