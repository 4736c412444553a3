"""Issue 23's "SQLite behaviour and figures unchanged": `parlance bench load` (one server on
SQLite) of one commit against another, alternated in one session so that both see the same
machine, several pairs, medians and their ratios.

    python docs/load/sqlite-vs-ref.py REF [--this THIS] [--out DIR] [--pairs N] [--nice N]
                                      [-- BENCH LOAD OPTIONS]

REF and THIS are each a commit (a detached git worktree is made for it under /tmp, once) or
the directory of a checkout; THIS defaults to this checkout. The store's own cost on SQLite is
the pair around the store interface (issue 23), both without sign-in:

    python docs/load/sqlite-vs-ref.py 643970d --this e0d4e3b --out docs/load/sqlite-store-pair

(643970d: the last commit before sessions/backends/; e0d4e3b: the store on either backend.)
Each side runs with the interpreter running this script, importing its own checkout: the flat
layout of 0e60e30 and before as ``PYTHONPATH=DIR python -m server.cli``; the later layout
(``parlance.server``, ...) through a small package ``parlance`` under /tmp whose ``__path__`` is
the checkout (so the editable install of the venv is not used). Where a side has sign-in
(``bench load --auth``) it runs ``--auth off``: the comparison is the store and the learner
host, not the cost of sign-in (that is `bench load --auth compare`, docs/load/README.md). Each
side runs its own `bench load --repeat 1` (its own server, its own load generator) per pair,
in the order ref, this, this, ref, ...; OUT_DIR gets every run's JSON and `summary.json`.
Options after ``--`` go to every `bench load` (a tiny check: ``-- --teachers 4 --seconds 3
--saturation-clients 2 --saturation-seconds 2``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parents[2]
FIGURES = (("load", "p50_ms"), ("load", "p95_ms"), ("load", "p99_ms"),
           ("load", "server_cpu_ms_per_answer"), ("saturation", "achieved_per_s"))
PARTS = ("decode", "learner", "commit", "view", "http_and_client")


def git(*args: str, cwd: pathlib.Path = HERE) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True,
                          text=True).stdout.strip()


def checkout(where: str) -> pathlib.Path:
    """The directory of ``where``: itself if it is one, else a detached worktree of the commit
    (made once, reused by later runs)."""
    if pathlib.Path(where).is_dir():
        return pathlib.Path(where).resolve()
    sha = git("rev-parse", "--verify", f"{where}^{{commit}}")
    folder = pathlib.Path(tempfile.gettempdir()) / f"parlance-ref-{sha[:10]}"
    if not (folder / ".git").exists():
        git("worktree", "add", "--detach", str(folder), sha)
    return folder


class Side:
    """How to run `bench load` of one checkout."""

    def __init__(self, name: str, folder: pathlib.Path):
        self.name, self.folder = name, folder
        self.commit = git("rev-parse", "--short", "HEAD", cwd=folder)
        self.flat = not (folder / "server" / "cli" / "__main__.py").exists()
        cli = folder / "server" / ("commands.py" if self.flat else "cli/serve.py")
        self.has_auth = '"--auth"' in cli.read_text()
        self.env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                    "MKL_NUM_THREADS": "1"}
        if self.flat:  # the flat layout of the time: `server.cli` on PYTHONPATH
            self.module = "server.cli"
            self.env["PYTHONPATH"] = str(folder)
        else:  # `parlance.<folder>` is the checkout's folder, whatever the venv installed
            key = hashlib.sha1(str(folder).encode()).hexdigest()[:8]  # one per checkout
            shim = pathlib.Path(tempfile.gettempdir()) / f"parlance-shim-{self.commit}-{key}"
            (shim / "parlance").mkdir(parents=True, exist_ok=True)
            (shim / "parlance" / "__init__.py").write_text(f"__path__ = [{str(folder)!r}]\n")
            self.module = "parlance.server.cli"
            self.env["PYTHONPATH"] = str(shim)

    def imports_itself(self) -> bool:
        """Whether the interpreter, as this side runs it, imports this side's checkout."""
        name = "server" if self.flat else "parlance.server"
        found = subprocess.run(
            [sys.executable, "-c", f"import {name} as m; print(m.__path__[0])"],
            env=self.env, cwd=self.folder, capture_output=True, text=True, check=True)
        return pathlib.Path(found.stdout.strip()).resolve() == (self.folder / "server").resolve()

    def bench(self, out: pathlib.Path, extra: list[str], nice: int) -> dict:
        command = [sys.executable, "-m", self.module, "bench", "load", "--repeat", "1",
                   "--json", str(out), *(["--auth", "off"] if self.has_auth else []), *extra]
        if nice:
            command = ["nice", "-n", str(nice), *command]
        subprocess.run(command, check=True, env=self.env, cwd=self.folder)
        return json.loads(out.read_text())


def median_of(runs: list[dict], section: str, figure: str) -> tuple[list[float], float]:
    values = [r[section][figure] for r in runs]
    return values, statistics.median(values)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    argv = argv[:argv.index("--")] if "--" in argv else argv
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("ref", help="the reference: a commit or a checkout's directory")
    p.add_argument("old_out", nargs="?", help=argparse.SUPPRESS)  # the old OUT_DIR [PAIRS] form
    p.add_argument("old_pairs", nargs="?", type=int, help=argparse.SUPPRESS)
    p.add_argument("--this", default=str(HERE), help="a commit or a directory (default: here)")
    p.add_argument("--out", help="where the runs' JSON go (default: a temporary directory)")
    p.add_argument("--pairs", type=int, default=3, help="pairs of runs (default: 3)")
    p.add_argument("--nice", type=int, default=0, help="run the benches under nice -n N")
    args = p.parse_args(argv)
    out = pathlib.Path(args.out or args.old_out or tempfile.mkdtemp(prefix="sqlite-vs-ref-"))
    pairs = args.old_pairs or args.pairs
    out.mkdir(parents=True, exist_ok=True)
    sides = {"ref": Side("ref", checkout(args.ref)), "this": Side("this", checkout(args.this))}
    for side in sides.values():
        if not side.imports_itself():
            print(f"{side.name} ({side.folder}) does not import its own checkout", file=sys.stderr)
            return 1
        print(f"{side.name}: {side.commit} in {side.folder} "
              f"({'flat layout' if side.flat else 'parlance.*'}"
              f"{', --auth off' if side.has_auth else ''})", flush=True)
    runs: dict[str, list[dict]] = {"ref": [], "this": []}
    for i in range(pairs):
        for name in ("ref", "this") if i % 2 == 0 else ("this", "ref"):
            runs[name].append(sides[name].bench(out / f"{name}-{i}.json", extra, args.nice))
    summary: dict = {"ref": sides["ref"].commit, "this": sides["this"].commit, "pairs": pairs,
                     "bench_options": extra, "figures": {}}
    print(f"this {sides['this'].commit} / ref {sides['ref'].commit}, {pairs} pairs alternated:")
    for section, figure in FIGURES:
        this, m_this = median_of(runs["this"], section, figure)
        ref, m_ref = median_of(runs["ref"], section, figure)
        ratio = m_this / m_ref if m_ref else float("nan")
        summary["figures"][f"{section}.{figure}"] = {"this": this, "ref": ref, "ratio": ratio}
        print(f"  {section} {figure}: this {this} ref {ref}, ratio of medians {ratio:.3f}")
    for part in PARTS:
        this = [r["load"].get("where", {}).get(part, {}).get("median_ms") for r in runs["this"]]
        ref = [r["load"].get("where", {}).get(part, {}).get("median_ms") for r in runs["ref"]]
        summary["figures"][f"where.{part}"] = {"this": this, "ref": ref}
        print(f"  where {part} (median ms per run): this {this} ref {ref}")
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"  runs and summary.json in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
