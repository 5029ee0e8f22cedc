"""Comparisons timed by `scripts/benchmark.py`, one module per area.

Each module has `compare(quick: bool) -> list[Comparison]`, timing our code and a
named peer in the same process, one after the other.
"""
