"""The numbers that name a run, written so that they read back exactly.

A run's path carries its parameters (``alpha~1.02/phi~0.652/gammadot~1e-04/
mu~inf/N~1024``) and the workflow hands the path's values to the engine, so a
value whose text does not read back as the configured number would run a
different scene than the one configured. Each format below is canonical (one
text per number, so one path per run) and exact: ``float(text) == value``.

The short forms of every earlier path are kept (``1.02``, ``0.652``,
``1e-04``), so finished runs keep their names; a value that needs more digits
gets them (``alpha~1.025``, ``gammadot~2.5e-04``).

Tests: tests/test_naming.py (round trip of random values, the short forms,
refusals, the wildcard patterns).
"""
import math
import re

#: Regular expressions of the canonical texts (Snakemake's wildcard
#: constraints): the shortest form first, then only as many further digits as
#: the value needs (no trailing zero beyond the minimum, so a path names one
#: number in one way).
ALPHA_PATTERN = r"[0-9]+\.[0-9]{2}([0-9]*[1-9])?"
PHI_PATTERN = r"0\.[0-9]{3}([0-9]*[1-9])?"
RATE_PATTERN = r"[1-9](\.[0-9]*[1-9])?e[-+][0-9]{2,3}"
MU_PATTERN = r"inf|[0-9]+(\.[0-9]*[1-9])?(e[-+][0-9]{2,3})?"
NUMBER_PATTERN = r"[0-9]+(\.[0-9]*[1-9])?(e[-+][0-9]{2,3})?"
#: A replica's suffix of a run's name: empty for replica 0 (so a scale without
#: replicas keeps its paths), ``.replica~k`` for k >= 1.
REPLICA_PATTERN = r"(\.replica~[1-9][0-9]*)?"


class NamingError(ValueError):
    """A value that has no exact name (one line, naming the value)."""


def _finite(value, what):
    value = float(value)
    if not math.isfinite(value) or value < 0:
        raise NamingError(f"{what} = {value!r}: a run is named by a finite, non-negative number")
    return value


def decimals(value, places, what="value"):
    """``value`` in fixed point with at least ``places`` decimals, and as many
    more as it takes to read back exactly: ``decimals(1.02, 2) == "1.02"``,
    ``decimals(1.025, 2) == "1.025"``, ``decimals(1.0, 2) == "1.00"``."""
    value = _finite(value, what)
    # Python's repr is the shortest text that reads back as the same double;
    # its count of decimals is the most a fixed-point form needs.
    shortest = repr(value)
    if "e" in shortest:
        raise NamingError(f"{what} = {value!r} has no fixed-point name; "
                          f"use a value between 1e-4 and 1e16")
    needed = len(shortest.split(".")[1].rstrip("0")) if "." in shortest else 0
    return f"{value:.{max(places, needed)}f}"


def scientific(value, what="value"):
    """``value`` as ``m.mmme±XX`` with the fewest mantissa digits that read
    back exactly: ``scientific(1e-4) == "1e-04"``,
    ``scientific(2.5e-4) == "2.5e-04"``."""
    value = _finite(value, what)
    if value == 0:
        raise NamingError(f"{what} = {value!r} has no scientific name (it must be > 0)")
    for digits in range(17):   # 17 significant digits always read back
        text = f"{value:.{digits}e}"
        if float(text) == value:
            break
    mantissa, exponent = text.split("e")
    return f"{mantissa}e{int(exponent):+03d}"


def general(value, what="value"):
    """The shortest exact text of ``value`` (``0.05``, ``0.1``, ``2.5``,
    ``1e-05``): Python's repr, with an integer-valued float written as an
    integer (``2`` rather than ``2.0``)."""
    value = _finite(value, what)
    if value.is_integer() and abs(value) < 1e16:
        return str(int(value))
    text = repr(value)
    if "e" in text:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}e{int(exponent):+03d}"
    return text


def alpha_text(alpha):
    """An aspect ratio: ``1.00``, ``1.02``, ``2.50``, ``1.025``."""
    return decimals(alpha, 2, "alpha")


def phi_text(phi):
    """A packing fraction: ``0.652``, ``0.6525``."""
    return decimals(phi, 3, "phi")


def rate_text(gammadot):
    """A shear rate: ``1e-04``, ``2.5e-04``."""
    return scientific(gammadot, "gammadot")


def mu_text(mu):
    """A friction cap: ``inf`` (none), ``0.1``, ``2``."""
    if math.isinf(float(mu)) and float(mu) > 0:
        return "inf"
    return general(mu, "mu")


def replica_text(replica):
    """A replica's suffix: ``""`` for replica 0, ``".replica~2"`` for 2."""
    if isinstance(replica, bool) or not isinstance(replica, int) or replica < 0:
        raise NamingError(f"replica = {replica!r}: a replica is a whole number >= 0")
    return f".replica~{replica}" if replica else ""


def replica_index(text):
    """The replica a suffix names (``""`` is replica 0)."""
    if text == "":
        return 0
    if re.fullmatch(REPLICA_PATTERN, text) is None:
        raise NamingError(f"{text!r} is not a replica's name (.replica~k, k >= 1)")
    return int(text[len(".replica~"):])


def read(text):
    """The number a name stands for (``inf`` included)."""
    return float(text)
