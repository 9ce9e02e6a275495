"""Shared test settings.

- hypothesis: a profile sized for a 2-core CI machine;
- numba: one thread unless a test asks for more (the test systems are small,
  and idle worker threads only cost time on a shared machine);
- the table of worst values of the hard-case tests (tests/hard_report.py).
"""
import numba
from hypothesis import settings

settings.register_profile("ci", max_examples=60, deadline=None)
settings.load_profile("ci")
numba.set_num_threads(1)


def pytest_terminal_summary(terminalreporter):
    """Print the worst values the hard-case tests measured (and write them
    to ``$SHEARJAM_REPORT`` when set); see tests/hard_report.py."""
    import hard_report

    if not hard_report.WORST:
        return
    terminalreporter.section("hard cases: worst values measured"
                             + (" (full length)" if hard_report.FULL else " (scaled down)"))
    for (case, quantity), value in sorted(hard_report.WORST.items()):
        terminalreporter.write_line(f"{case:40s} {quantity:34s} {value:.3g}")
    path = hard_report.write_report()
    if path:
        terminalreporter.write_line(f"written to {path}")
