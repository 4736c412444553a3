"""The one thing pyproject.toml cannot say: install the checkout's top-level folders under one name.

`learner/`, `speech/`, `sessions/`, `server/` and `webui/` stay at the top of the repository (the
product's layout) and are installed as `parlance.learner`, ..., every folder below them included
(the folders of recordings under speech/data are namespace packages holding only data).
"""

from setuptools import find_namespace_packages, setup

TOPS = ("learner", "speech", "sessions", "server", "webui")

setup(
    packages=[f"parlance.{p}" for p in find_namespace_packages(include=[f"{t}*" for t in TOPS])],
    package_dir={f"parlance.{t}": t for t in TOPS},
)
