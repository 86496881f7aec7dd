"""sanddemon.analysis: figures, the command line, reports and benchmarks."""
