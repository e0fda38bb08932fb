"""The Schematic tab: the loop unrolled, with the incident isolated at the slider's time."""
