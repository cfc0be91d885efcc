"""Memetic search: the hybrid genetic search of Vidal et al. (2012) on the paper's model.

Children of the GA are split into routes and educated by a granular local search
(:mod:`.local_search`); a small population of educated individuals survives without clones
(:mod:`.engine`). Solutions are padded route arrays (:mod:`.routes`) timed exactly, one route
at a time (:mod:`.timing`).
"""
