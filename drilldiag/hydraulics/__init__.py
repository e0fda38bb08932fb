"""Hydraulics of eq. 2 in scaled units (bar, L/min, s)."""
