"""The live tests' incident log: which sample, how much of it, and its H0 interval (a module of its own so
that test files import it by bare name; "conftest" names several files of this suite)."""

from pathlib import Path

SAMPLE = Path(__file__).resolve().parents[2] / "sample_data" / "lost_circulation.csv"
#: The first 950 s: the H0 interval 0-600 s, then the 1000 L/min loss of 700-880 s, ended before the cut.
ROWS = 9500
CALIBRATION = "0:600"
