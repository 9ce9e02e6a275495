"""Worst values measured by the hard-case tests (tests/test_hard_cases.py,
tests/test_bad_input.py).

Each test calls ``record(case, quantity, value)``; the largest value of each
``(case, quantity)`` is kept. ``tests/conftest.py`` prints the table at the end
of the session and, when ``SHEARJAM_REPORT`` names a file, writes it there as
JSON. The numbers are what the closing note of a hard-case run quotes.
"""
import json
import math
import os

#: Run the long cases at full length (``SHEARJAM_FULL=1``); scaled down otherwise.
FULL = os.environ.get("SHEARJAM_FULL", "") == "1"

#: (case, quantity) -> worst value seen
WORST = {}
#: case -> its pass criterion (the first line of the test's docstring)
CRITERIA = {}


def record(case, quantity, value, criterion=None):
    """Keep the largest ``value`` seen for ``quantity`` of ``case``."""
    value = float(value)
    key = (case, quantity)
    if key not in WORST or value > WORST[key] or math.isnan(value):
        WORST[key] = value
    if criterion is not None:
        CRITERIA[case] = criterion


def as_items():
    """The table and criteria as JSON-able lists (what an xdist worker sends)."""
    return [[case, quantity, value, CRITERIA.get(case)]
            for (case, quantity), value in WORST.items()]


def merge_items(items):
    """Take in another process's ``as_items``."""
    for case, quantity, value, criterion in items:
        record(case, quantity, value, criterion)


def as_document():
    """The table as a JSON-able dict: case -> {quantity: worst value}."""
    document = {}
    for (case, quantity), value in sorted(WORST.items()):
        document.setdefault(case, {})[quantity] = value
    return {"full_length": FULL, "cases": document, "criteria": dict(CRITERIA)}


def write_report():
    """Write the table to ``$SHEARJAM_REPORT`` (if set and anything was recorded)."""
    path = os.environ.get("SHEARJAM_REPORT")
    if path and WORST:
        with open(path, "w") as handle:
            json.dump(as_document(), handle, indent=1, sort_keys=True)
        return path
    return None
