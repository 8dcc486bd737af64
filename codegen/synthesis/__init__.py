"""Inner-loop robust synthesis (paper §5.2): generalised plant of Fig. 10, H∞ via slycot,
robust-stability (μ upper bound) analysis, reduction, discretisation, design file."""
