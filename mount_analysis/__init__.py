"""Analysis and simulation of powertrain (engine) mounting systems."""

__version__ = '0.1.0'
