"""Server: the imperative shell, in rooms by concern. ``cli`` (the `parlance` command) starts
``http`` (the FastAPI app), which calls ``teaching`` (the service, the learners, the views);
``scene`` (the viser 3D scene) sits beside teaching. ``settings`` is what they share.

It calls `learner`, `speech` and `sessions`; nothing there imports it.
"""
