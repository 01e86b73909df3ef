"""Composition of the blocks: direct simulation, co-simulation master and the acrobike CLI."""
