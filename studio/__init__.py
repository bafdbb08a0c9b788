"""RbD Studio: robot programming by demonstration, after Guenter (EPFL thesis, 2009)."""

__version__ = "0.1.0"
