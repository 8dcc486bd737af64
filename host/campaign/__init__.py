"""`sewt campaign`: envelope sweeps and Monte Carlo of the SIL on Dask distributed."""
