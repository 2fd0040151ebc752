"""Evolving the upper layer's 26 parameters with CMA-ES against Eq. 7 (paper Section III.A)."""
