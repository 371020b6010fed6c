"""Benchmarks: tracers, frame times and the meshing route, reported as tables."""
