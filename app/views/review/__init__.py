"""The Review tab (for an operator): the events table and the three time-series plots of a diagnosis."""
