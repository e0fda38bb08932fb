"""Monte Carlo evaluation of the detectors on simulated scenarios (``drilldiag evaluate``)."""
