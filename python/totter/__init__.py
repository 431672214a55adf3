"""Totter: evolve QWOP gaits with genetic algorithms on a native QWOP simulation."""

__version__ = "0.1.0"
