"""Benchmarks of the co-simulation master (``make bench`` -> bench/results.json); not tests."""
