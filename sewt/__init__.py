"""sewt — simulation-enhanced wind tunnel toolchain."""

__version__ = "0.1.0"
