"""pyproject.toml's packaging: every folder that ships files is a declared package, so a fresh
`pip install -e .` has nothing to warn about ("Package would be ignored") and no data is lost."""

from __future__ import annotations

import pathlib
import tomllib

from setuptools import find_namespace_packages

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def declared_packages() -> set[str]:
    return set(find_namespace_packages(where=str(ROOT), include=CONFIG["packages"]["find"]["include"]))


def test_every_folder_holding_a_shipped_file_is_a_declared_package():
    packages = declared_packages()
    shipped = set()
    for package, patterns in CONFIG["package-data"].items():
        for pattern in patterns:
            for path in (ROOT / package.replace(".", "/")).glob(pattern):
                shipped.add(path.parent.relative_to(ROOT).as_posix().replace("/", "."))
    assert shipped, "the package data patterns match no file"
    assert shipped - packages == set()


def test_every_python_package_of_the_app_is_declared_and_no_test_is():
    packages = declared_packages()
    for top in ("learner", "speech", "sessions", "server", "webui"):
        for init in (ROOT / top).glob("**/__init__.py"):
            name = init.parent.relative_to(ROOT).as_posix().replace("/", ".")
            assert name in packages, name
    assert not any(p.startswith("tests") for p in packages)


def test_the_editable_install_is_a_plain_path_entry_so_setuptools_has_nothing_to_warn_about():
    """With the packages mapped from the checkout's root, setuptools' editable install writes a
    .pth instead of an import finder, whose notice ("be careful with folders ... of the same
    name") a fresh `pip install -e .` used to print."""
    assert CONFIG.get("package-dir") == {"": "."}
