"""Log reading and validation: any supported file -> a :class:`Log` in the canonical columns."""

from drilldiag.logs.log import Log
from drilldiag.logs.mapping import Mapping, load_mapping
from drilldiag.logs.reader import read_log, write_log

__all__ = ["Log", "Mapping", "load_mapping", "read_log", "write_log"]
