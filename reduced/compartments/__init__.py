"""placeholder"""
from .geometry import Geometry, Compartments, compartments
from .law import stationary_law, cluster_law, cluster_fraction_distribution, time_stationary_law
