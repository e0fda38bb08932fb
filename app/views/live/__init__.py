"""The Live view: a log replayed at 1× to 50× (or a file being written) through the incremental
diagnosis, with rolling plots, the rig state, an alarm banner and an acknowledge button."""
