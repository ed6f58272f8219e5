"""Input checks shared by every public entry point.

Each refuses bad input with a :class:`ParameterError` that says what was received and
what was expected, e.g. ``dt = -0.01; expected a finite number > 0``.
"""

from __future__ import annotations

import numbers

from .errors import ParameterError


def require_number(name: str, value, minimum: float | None = None, strict: bool = False) -> float:
    """A finite real number, ``> minimum`` if ``strict`` else ``>= minimum``."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    ok = ok and value == value and abs(value) != float("inf")
    if ok and minimum is not None:
        ok = value > minimum if strict else value >= minimum
    if not ok:
        bound = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
        raise ParameterError(f"{name} = {value!r}; expected a finite number{bound}")
    return float(value)


def require_integer(name: str, value, minimum: int, maximum: int | None = None,
                    why: str = "") -> int:
    """An integer ``>= minimum`` and, if given, ``<= maximum`` (bools refused); ``why``
    explains the maximum in the message."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ParameterError(f"{name} = {value!r}; expected an integer >= {minimum}")
    if maximum is not None and value > maximum:
        raise ParameterError(f"{name} = {value!r} is too large; expected at most {maximum:g}"
                             + (f" ({why})" if why else ""))
    return int(value)


def require_choice(name: str, value, options) -> str:
    """One of ``options``."""
    if value not in options:
        raise ParameterError(f"{name} = {value!r}; valid values are {', '.join(options)}")
    return value


def lookup(what: str, value, table: dict):
    """``table[value]``; an unknown ``value`` is refused naming the valid keys."""
    try:
        return table[value]
    except (KeyError, TypeError):
        raise ParameterError(
            f"unknown {what} {value!r}; valid ones are {', '.join(table)}"
        ) from None
