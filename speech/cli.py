"""`parlance speech features|check` and `parlance bench speech`.

Heavy modules (librosa, numba, scikit-learn) are imported inside the commands, so that
`parlance --help` stays instant.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

from parlance.speech.frontend import SETTINGS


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
                       help="DIR/<word>/<name>.{wav,flac,ogg}, or DIR/<speaker>/<word>/<name> for "
                            "several speakers (one row each); default: the shipped database")
    _base_dir_option(check)
    check.add_argument("--frontend", choices=SETTINGS, default="default",
                       help="front-end setting (speech/frontend.py; default: default)")
    check.add_argument("--compare", choices=SETTINGS, metavar="SETTING",
                       help=f"also check with this setting, side by side ({', '.join(SETTINGS)})")
    check.add_argument("--json", type=pathlib.Path, metavar="FILE", help="also write the report")
    check.set_defaults(func=check_command)

    b = bench.add_parser("speech", help="time from a 1.5 s recording to its signal")
    b.add_argument("--runs", type=int, default=5, help="fresh processes for cold/import (5)")
    b.add_argument("--json", type=pathlib.Path, metavar="FILE", help="also write the figures")
    b.set_defaults(func=bench_command)


def _base_dir_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--base-dir", type=pathlib.Path, metavar="DIR",
                        help="your own 20 base-word recordings (default: the shipped ones)")


def _extractor(args, setting: str = "default"):
    from parlance.speech.features import SignalExtractor

    frontend = SETTINGS[setting]
    if args.base_dir:
        return SignalExtractor.from_dir(args.base_dir, frontend)
    return SignalExtractor.default(frontend)


def features_command(args) -> int:
    import numpy as np

    from parlance.speech.errors import AudioError, DatabaseError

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
    from parlance.speech.check import check_database, speaker_dirs
    from parlance.speech.database import format_skipped, shipped_database_dir
    from parlance.speech.errors import DatabaseError

    root = args.dir or shipped_database_dir()
    settings = [args.frontend] + ([args.compare] if args.compare and args.compare != args.frontend else [])
    try:
        speakers = speaker_dirs(root)
        reports = {}  # setting -> speaker -> report
        for setting in settings:
            extractor = _extractor(args, setting)
            extractor.warm_up()
            reports[setting] = {name: check_database(path, extractor) for name, path in speakers.items()}
    except DatabaseError as exc:
        print(exc, file=sys.stderr)
        return 2
    first = reports[settings[0]]
    if len(settings) == 1 and len(first) == 1:
        (output,) = first.values()
        _print_one(output)
    else:
        print(f"{root}: {len(first)} speaker{'s' if len(first) != 1 else ''}, "
              f"front-end {' vs '.join(settings)}")
        print(f"{'speaker':14s} {'takes':>5s} {'skipped':>7s}   " + "   ".join(
            f"{'accuracy':>8s} {'own-cov':>7s} {'ratio':>5s} ({s})" for s in settings))
        for name in first:
            row = [reports[s][name] for s in settings]
            print(f"{name:14s} {row[0]['recordings']:5d} {len(row[0]['skipped']):7d}   " + "   ".join(
                f"{r['accuracy']:8.3f} {r['accuracy_own_covariance']:7.3f} {r['within_between_ratio']:5.2f} "
                f"{'':{len(s) + 2}s}"
                for r, s in zip(row, settings)).rstrip())
        for name, r in first.items():
            if r["skipped"]:
                print(f"{name}: " + format_skipped(_skipped(r)))
        output = {"database": str(root), "settings": settings,
                  "speakers": {name: {s: reports[s][name] for s in settings} for name in first}}
    if args.json:
        args.json.write_text(json.dumps(output, indent=2) + "\n")
    return 0


def _skipped(report):
    from parlance.speech.database import Skipped

    return [Skipped(**s) for s in report["skipped"]]


def _print_one(report) -> None:
    from parlance.speech.database import format_skipped

    print(f"database {report['database']}: {report['words']} words, {report['recordings']} recordings")
    if report["skipped"]:
        print(format_skipped(_skipped(report)))
    print(f"extraction: {report['extraction_ms_per_recording']:.1f} ms per recording (no cache)")
    print(f"signal distance, same word / different words: {report['within']:.3f} / "
          f"{report['between']:.3f} (ratio {report['within_between_ratio']:.2f})")
    print(f"cross-validated accuracy, Gaussian with one covariance for all words (as the learner), "
          f"all {report['words']} words: {report['accuracy']:.3f} "
          f"(a covariance per word: {report['accuracy_own_covariance']:.3f})")
    for name, accuracy in report["subsets"].items():
        print(f"  {name}: {accuracy:.3f}")
    print("per word:")
    for word, accuracy in report["per_word"].items():
        print(f"  {word:12s} {accuracy:.3f}")


def bench_command(args) -> int:
    from parlance.speech.bench import run

    figures = run(runs=args.runs)
    print(f"import speech.features: {figures['import_s']:.2f} s (median of {args.runs} processes)")
    print(f"cold, first signal in a process (loads base words, numba kernel): "
          f"{figures['cold_ms']:.0f} ms (median of {args.runs} processes)")
    print(f"warm_up() at start-up: {figures['warm_up_s']:.2f} s")
    print(f"first word after warm_up(): {figures['first_after_warm_up_ms']:.1f} ms, numba compiled "
          f"{'SOMETHING (a bug)' if figures['compiled_after_warm_up'] else 'nothing'}")
    print(f"warm, 1.5 s recording -> signal (decode, trim, MFCC, DTW to 20 base words x "
          f"{len(SETTINGS['default'].voices)} voices): {figures['warm_ms']:.2f} ms "
          f"(median of {figures['warm_runs']} calls; CPU time {figures['warm_cpu_ms']:.2f} ms)")
    print(f"  reference in the same run, the paper's front-end (1 voice): "
          f"{figures['reference_warm_ms']:.2f} ms (CPU {figures['reference_cpu_ms']:.2f} ms); ratio {figures['warm_over_reference']:.2f} "
          f"(load average {figures['load_average_1min']:.1f})")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2) + "\n")
    return 0
