"""Packaging: one installed name (`parlance`), every folder that ships files declared, so a fresh
`pip install -e .` has nothing to warn about ("Package would be ignored") and no data is lost."""

from __future__ import annotations

import pathlib
import subprocess
import sys
import tomllib
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
TOPS = ("learner", "speech", "sessions", "server", "webui")


def declared_packages() -> set[str]:
    """The packages setup.py declares, by running its own rule."""
    code = (ROOT / "setup.py").read_text().replace("setup(", "print(repr(dict(", 1)
    code = code[:code.rindex(")")] + ")))"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout
    return set(eval(out)["packages"])


def test_every_package_is_installed_under_the_one_name_parlance():
    packages = declared_packages()
    assert packages and all(p.startswith("parlance.") for p in packages)
    assert {p.split(".")[1] for p in packages} == set(TOPS)


def test_every_folder_holding_a_shipped_file_is_a_declared_package():
    packages = declared_packages()
    shipped = set()
    for package, patterns in CONFIG["package-data"].items():
        folder = ROOT / package.removeprefix("parlance.").replace(".", "/")
        for pattern in patterns:
            for path in folder.glob(pattern):
                shipped.add("parlance." + path.parent.relative_to(ROOT).as_posix().replace("/", "."))
    assert shipped, "the package data patterns match no file"
    assert shipped - packages == set()


def test_every_python_package_of_the_app_is_declared_and_no_test_is():
    packages = declared_packages()
    for top in TOPS:
        for init in (ROOT / top).glob("**/__init__.py"):
            name = "parlance." + init.parent.relative_to(ROOT).as_posix().replace("/", ".")
            assert name in packages, name
    assert not any(".tests" in p or p.startswith("tests") for p in packages)


def test_the_code_imports_only_the_installed_name():
    """A module that imported `learner` or `server` at the top level would work in the checkout
    (its folder is on sys.path there) and fail once installed."""
    import re

    offenders = []
    # docs/results/variants, null/mixture and reliability run on clones of older commits (their READMEs say which)
    pinned = ("docs/results/variants/", "docs/results/null/mixture/", "docs/results/reliability/")
    for top in (*TOPS, "tests", "scripts", "docs"):
        for path in (ROOT / top).rglob("*.py"):
            if path.relative_to(ROOT).as_posix().startswith(pinned):
                continue
            for n, line in enumerate(path.read_text().splitlines(), 1):
                if re.match(rf"\s*(from|import) ({'|'.join(TOPS)})(\.|\s|$)", line):
                    offenders.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert offenders == []


@pytest.mark.slow
def test_a_wheel_holds_one_top_level_package(tmp_path):
    pytest.importorskip("setuptools", minversion="77")
    wheel_dir = tmp_path / "wheel"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(wheel_dir), str(ROOT)], check=True, capture_output=True)
    (wheel,) = wheel_dir.glob("parlance-*.whl")
    tops = {name.split("/")[0] for name in zipfile.ZipFile(wheel).namelist()}
    assert {t for t in tops if not t.endswith(".dist-info")} == {"parlance"}
