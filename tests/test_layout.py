"""The house: which package may import which. Arrows point one way (the brief, issue 23):
`server` uses the rest, `learner` and `speech` import nothing of `server`, `sessions` or `webui`;
inside `server`, cli -> http -> teaching, with scene and auth beside teaching, and no import
circle."""

from __future__ import annotations

import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
TOPS = ("learner", "speech", "sessions", "server", "webui")

# room -> the rooms it may import (settings is the server's shared leaf)
SERVER_ROOMS = {"cli": {"http", "teaching", "scene", "auth", "settings"},
                "http": {"teaching", "scene", "auth", "settings"},
                "teaching": {"settings"}, "scene": {"settings"}, "auth": {"settings"},
                "settings": set()}
FORBIDDEN = {"learner": {"server", "sessions", "webui"}, "speech": {"server", "sessions", "webui"},
             "sessions": {"server", "webui"}}


def modules() -> dict[str, pathlib.Path]:
    found = {}
    for top in TOPS:
        for path in (ROOT / top).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found["parlance." + ".".join(parts)] = path
    return found


def imports_of(path: pathlib.Path, known: dict) -> set[str]:
    """The modules a file imports: ``from pkg import sub`` names the submodule, not the package."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("parlance."):
            subs = {f"{node.module}.{a.name}" for a in node.names} & known.keys()
            names.update(subs)
            if len(subs) < len(node.names):
                names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names if a.name.startswith("parlance."))
    return names


def graph() -> dict[str, set[str]]:
    mods = modules()
    return {m: {i for i in imports_of(p, mods) if i in mods and i != m} for m, p in mods.items()}


def test_learner_speech_and_sessions_import_nothing_of_what_uses_them():
    for module, targets in graph().items():
        top = module.split(".")[1]
        for target in targets:
            assert target.split(".")[1] not in FORBIDDEN.get(top, set()), f"{module} imports {target}"


def room(module: str) -> str | None:
    parts = module.split(".")
    return parts[2] if len(parts) > 2 and parts[1] == "server" else None


def test_server_rooms_import_only_downwards():
    for module, targets in graph().items():
        here = room(module)
        if here is None:
            continue
        for target in targets:
            there = room(target)
            if there is not None and there != here:
                assert there in SERVER_ROOMS[here], f"{module} ({here}) imports {target} ({there})"


def test_no_import_circle_anywhere():
    g = graph()
    state: dict[str, int] = {}

    def visit(m, stack):
        state[m] = 1
        for t in sorted(g[m]):
            if state.get(t) == 1:
                raise AssertionError("import circle: " + " -> ".join(stack[stack.index(t):] + [t]))
            if t not in state:
                visit(t, stack + [t])
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            visit(m, [m])


def test_no_file_of_the_app_is_over_400_lines():
    long = [f"{p.relative_to(ROOT)} ({n})" for p in modules().values()
            if (n := len(p.read_text().splitlines())) > 400]
    assert long == []
