"""The build: compose strata, graph and cells into a certified stratification (flat, or by orbits).

The top of the core: may import every other core package; nothing in the core imports it.
"""
