"""The `parlance` command: `serve`, the benchmarks, and the scripted teacher they use."""
