"""Scene memory: occupancy from depth, the topometric graph G, the neural field F, goal queries,
and the map bundle that holds them. Built from a recording alone (:func:`build_map`); exploring a
house to get one is :mod:`lognav.pipeline`'s job.

Usage::

    from lognav.memory import GoalQuery, load_bundle
    query = GoalQuery(load_bundle("house.lognav-map"), load_encoder())
    result = query.text("the bed in the bedroom")   # p_end, room, confidence or "not found"
"""

from .bundle import BundleError, MapBundle, load_bundle
from .field import FieldConfig, NeuralField
from .mapping import MappingConfig, build_map, cached_map, observe
from .occupancy import OccupancyConfig, OccupancyMap
from .query import GoalQuery, QueryConfig, QueryResult
from .topology import TopoGraph, TopologyConfig, build_topology

__all__ = [
    "BundleError", "FieldConfig", "GoalQuery", "MapBundle", "MappingConfig", "NeuralField", "OccupancyConfig",
    "OccupancyMap", "QueryConfig", "QueryResult", "TopoGraph", "TopologyConfig", "build_map", "build_topology",
    "cached_map", "load_bundle", "observe",
]
