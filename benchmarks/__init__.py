"""Benchmarks (``make bench``): speed figures with their floors, printed as a table."""
