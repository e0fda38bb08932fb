"""The Tuning tab (for a drilling engineer): Weibull fits of g under H0 and H1, and a what-if threshold."""
