"""Pure mathematics of clothstrata: no web, no storage (numpy, networkx, stdlib only)."""
