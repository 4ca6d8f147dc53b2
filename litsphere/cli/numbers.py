"""Number types of the CLI's flags: ASCII digits only, as a user types them.

Python's ``int`` and ``float`` also take ``1_000``, Arabic-Indic or full-width digits and
400-digit integers; a flag takes ``[+-]digits`` (at most MAX_DIGITS) for a count and a decimal or
exponent form (or inf / nan, which each command's range check then refuses by name) for a number.
A refusal is argparse's: ``argument --rings: invalid integer value: '1e9'``.
"""

from __future__ import annotations

import re

#: More digits than any count a flag takes can need (int() of a huge string costs quadratic time).
MAX_DIGITS = 18
_INTEGER = re.compile(rf"[+-]?[0-9]{{1,{MAX_DIGITS}}}")
_NUMBER = re.compile(r"[+-]?([0-9]{1,400}\.?[0-9]{0,400}|\.[0-9]{1,400})([eE][+-]?[0-9]{1,5})?"
                     r"|[+-]?(inf|infinity|nan)", re.IGNORECASE)


def integer(text: str) -> int:
    """A flag's count: ``[+-]`` and ASCII digits; ValueError (argparse's message) otherwise."""
    if not _INTEGER.fullmatch(text.strip()):
        raise ValueError(text)
    return int(text)


def number(text: str) -> float:
    """A flag's real number: ASCII decimal or exponent form, or inf / nan; ValueError otherwise."""
    if not _NUMBER.fullmatch(text.strip()):
        raise ValueError(text)
    return float(text)
