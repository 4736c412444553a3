"""`parlance speech features|check` and `parlance bench speech`.

Heavy modules (librosa, numba, scikit-learn) are imported inside the commands, so that
`parlance --help` stays instant.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys


def register(sub, bench) -> None:
    speech = sub.add_parser("speech", help="turn recordings into signals; check a speech database")
    commands = speech.add_subparsers(dest="speech_command", required=True, metavar="WHAT")

    features = commands.add_parser("features", help="print the 20-dim signal of each file")
    features.add_argument("files", nargs="+", type=pathlib.Path, metavar="FILE")
    _base_dir_option(features)
    features.set_defaults(func=features_command)

    check = commands.add_parser(
        "check", help="how separable the words of a speech database are (cross-validated)"
    )
    check.add_argument("dir", nargs="?", type=pathlib.Path, metavar="DIR",
                       help="DIR/<word>/<name>.{wav,flac,ogg}; default: the shipped database")
    _base_dir_option(check)
    check.add_argument("--json", type=pathlib.Path, metavar="FILE", help="also write the report")
    check.set_defaults(func=check_command)

    b = bench.add_parser("speech", help="time from a 1.5 s recording to its signal")
    b.add_argument("--runs", type=int, default=5, help="fresh processes for cold/import (5)")
    b.add_argument("--json", type=pathlib.Path, metavar="FILE", help="also write the figures")
    b.set_defaults(func=bench_command)


def _base_dir_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--base-dir", type=pathlib.Path, metavar="DIR",
                        help="your own 20 base-word recordings (default: the shipped ones)")


def _extractor(args):
    from speech.features import SignalExtractor

    return SignalExtractor.from_dir(args.base_dir) if args.base_dir else SignalExtractor.default()


def features_command(args) -> int:
    import numpy as np

    from speech.errors import AudioError, DatabaseError

    try:
        extractor = _extractor(args)
    except DatabaseError as exc:
        print(exc, file=sys.stderr)
        return 2
    failed = 0
    for path in args.files:
        try:
            signal = extractor.signal(path)
        except AudioError as exc:
            print(f"{path}: {exc}", file=sys.stderr)
            failed += 1
            continue
        print(f"{path}: " + np.array2string(signal, precision=4, max_line_width=10**6,
                                            separator=" ", floatmode="fixed")[1:-1].strip())
    return 1 if failed else 0


def check_command(args) -> int:
    import time

    from speech.check import separability, within_between
    from speech.database import SpeechDatabase, shipped_database_dir
    from speech.errors import DatabaseError

    try:
        extractor = _extractor(args)
        extractor.warm_up()
        db = SpeechDatabase(args.dir or shipped_database_dir(), extractor, cache=False)
        start = time.perf_counter()
        signals = db.all_signals()
        elapsed = time.perf_counter() - start
    except DatabaseError as exc:
        print(exc, file=sys.stderr)
        return 2
    n = sum(len(s) for s in signals.values())
    report = separability(signals)
    within, between = within_between(signals)
    report.update(
        database=str(db.path), words=len(signals), recordings=n,
        extraction_ms_per_recording=1000 * elapsed / n,
        within_between_ratio=within / between,
    )
    print(f"database {db.path}: {len(signals)} words, {n} recordings")
    print(f"extraction: {report['extraction_ms_per_recording']:.1f} ms per recording "
          f"({elapsed:.2f} s in all, no cache)")
    print(f"signal distance, same word / different words: {within:.3f} / {between:.3f} "
          f"(ratio {within / between:.2f})")
    print(f"cross-validated accuracy, per-word Gaussian, all {len(signals)} words: "
          f"{report['accuracy']:.3f}")
    for name, accuracy in report["subsets"].items():
        print(f"  {name}: {accuracy:.3f}")
    print("per word:")
    for word, accuracy in report["per_word"].items():
        print(f"  {word:12s} {accuracy:.3f}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0


def bench_command(args) -> int:
    from speech.bench import run

    figures = run(runs=args.runs)
    print(f"import speech.features: {figures['import_s']:.2f} s (median of {args.runs} processes)")
    print(f"cold, first signal in a process (loads base words, numba kernel): "
          f"{figures['cold_ms']:.0f} ms (median of {args.runs} processes)")
    print(f"warm_up() at start-up: {figures['warm_up_s']:.2f} s")
    print(f"warm, 1.5 s recording -> signal (decode, trim, MFCC, 20 DTW): "
          f"{figures['warm_ms']:.2f} ms (median of {figures['warm_runs']} calls)")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0
