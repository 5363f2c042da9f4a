"""sphwave: weakly-compressible SPH for the viscous standing wave (Macià et al. 2011)."""

__version__ = "0.1.0"
