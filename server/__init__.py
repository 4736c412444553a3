"""Server: the imperative shell. HTTP (FastAPI), the viser scene, threads and the `parlance` CLI.

It calls `learner`, `speech` and `sessions`; nothing there imports it.
"""
