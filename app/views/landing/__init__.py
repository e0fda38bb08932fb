"""The Cases tab: the bundled logs with their stories. Its Open buttons are inputs of the panel's log
selection (views/settings/callbacks.py), so it has no callbacks of its own."""
