"""Speed benchmarks, run by hand as `python -m benchmarks.<name>` from the repository root;
their results are in docs/benchmarks.md (benchmarks/README.md)."""
