"""`parlance simulate`, `parlance experiment` and `parlance bench learner`: the learner's shell."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict


def register(sub, bench) -> None:
    p = sub.add_parser("simulate", help="simulated teaching sessions, printing q(goal) over iterations",
                       description="Run simulated teachers and summarise how fast the taught task is learnt.")
    p.add_argument("--frame", choices=["feedback", "guidance", "auto"], default="feedback",
                   help="the learner's frame; auto: inferred with the task (give --teacher-frame)")
    p.add_argument("--teacher-frame", default="", metavar="FRAMES",
                   help="how the simulated teacher teaches, if not in the learner's frame: feedback, "
                        "guidance, or a switch such as feedback:40,guidance (40 answers, then guidance)")
    p.add_argument("--classifier", choices=["gaussian", "svm", "logreg"], default="gaussian")
    p.add_argument("--no-discriminative-focus", dest="discriminative_focus", action="store_false",
                   help="SVM/logreg: full EM for every hypothesis at every step (default: after 50 "
                        "signals only those near the best; the others keep the models of the last "
                        "refresh, learner.posterior.refresh)")
    p.add_argument("--em", choices=["full", "none"], default=None,
                   help="full EM or the paper's one step (default: full; with --frame auto none)")
    p.add_argument("--score", choices=["batch", "prequential", "units"], default=None,
                   help="default: batch; with --frame auto prequential (learner.agent.AUTO_SCORE); "
                        "units: a meaning a mixture of word units (learner.posterior.units)")
    p.add_argument("--words-per-meaning", type=int, default=1)
    p.add_argument("--mistakes", type=float, default=0.0, help="the teacher's mistake rate")
    p.add_argument("--buttons", type=float, default=0.0,
                   help="probability the teacher presses the known button instead of speaking")
    p.add_argument("--action-selection", choices=["egreedy", "random", "greedy", "uncertainty", "separate"],
                   default="egreedy")
    p.add_argument("--no-stall-guard", action="store_true",
                   help="no stall guard: a belief that stopped moving keeps the strategy's moves (learner.separation)")
    p.add_argument("--goal-distance", type=int, default=None, metavar="D",
                   help="the goal D moves from the start (0: the start itself; default: a goal drawn at random)")
    p.add_argument("--alpha", type=float, default=0.1, help="the learner's assumed teacher error rate")
    p.add_argument("--learn-reliability", action="store_true",
                   help="the score learns the teacher's error rates per session (their priors' means: "
                        "--alpha, 0.1) instead of fixing them")
    p.add_argument("--evidence", choices=("schwarz", "bayes"), default="schwarz",
                   help="how a hypothesis's Gaussian pays for its parameters: the Schwarz penalty, or "
                        "integrated out (learner.posterior.bayes)")
    p.add_argument("--em-restart", action="store_const", const=True, default=argparse.SUPPRESS,
                   help="Gaussian full EM: the hypotheses near the best go on with EM and also run it "
                        "from the signals' own groups, the better evidence kept (learner.posterior.batch; "
                        "the default)")
    p.add_argument("--no-em-restart", dest="em_restart", action="store_const", const=False,
                   default=argparse.SUPPRESS, help="the score's EM capped at --em-max-iter from its start only")
    p.add_argument("--units-gate", type=float, default=argparse.SUPPRESS, metavar="UNITS",
                   help="known frame, Gaussian: the word units' belief (learner.posterior.units) while "
                        "the signals fall in more than UNITS units a meaning (default: "
                        "learner.agent.UNITS_GATE, 2: several words a meaning)")
    p.add_argument("--no-units-gate", dest="units_gate", action="store_const", const=None,
                   default=argparse.SUPPRESS, help="one Gaussian a meaning whatever the signals (the paper's)")
    p.add_argument("--frame-switch", type=float, default=None, metavar="RATE",
                   help="with --frame auto: the prior chance per answer that the teacher changes how "
                        "they teach (fixed share over frames; needs the prequential score; default "
                        "learner.agent.FRAME_SWITCH, 0 with another score)")
    p.add_argument("--null-prior", type=float, default=None, metavar="P",
                   help="the prior probability that the words mean nothing (default "
                        "learner.agent.NULL_PRIOR, FRAME_NULL_PRIOR with --frame auto)")
    p.add_argument("--runs", type=int, default=4)
    p.add_argument("--iterations", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--jobs", type=int, default=-1, help="processes (default: all cores)")
    p.add_argument("--speech-dir", default=None,
                   help="speech database DIR/<word>/*.wav, or 'shipped' (its 12 takes a word); default: "
                        "the simulation set, 300 distinct takes a word, built once at first use")
    p.add_argument("--replay", action="store_true",
                   help="let the teacher say a take of the database again within a run (the simulation "
                        "before issue 20; replays make the robot confidently wrong)")
    p.add_argument("--synthetic", type=float, default=None, metavar="SEPARATION",
                   help="use synthetic Gaussian words of this separation instead of speech")
    p.add_argument("--json", default=None, metavar="FILE")
    p.set_defaults(func=_simulate)

    b = bench.add_parser("learner", help="time one learner update against the plain reference")
    b.add_argument("--json", default=None, metavar="FILE")
    b.add_argument("--sizes", default="50,100,200,400,1000", help="history lengths m")
    b.add_argument("--repeats", type=int, default=5)
    b.add_argument("--variants", default=None, metavar="NAMES",
                   help="only these updates, comma-separated (default: all; the selection rows follow "
                        "gaussian-em, the frame-inferred row needs it)")
    b.add_argument("--teacher-frame", choices=["feedback", "guidance"], default="feedback",
                   help="the frame the timed history is taught in (every row but the frame-inferred "
                        "ones knows it)")
    b.add_argument("--no-reference", action="store_true",
                   help="skip the plain reference's refit (minutes a row at large m): no ratio column")
    b.set_defaults(func=_bench)

    try:
        from parlance.learner.experiments import cli as experiments_cli
    except ImportError:  # the experiments package is optional while it is being built
        return
    if hasattr(experiments_cli, "register"):
        experiments_cli.register(sub)


def learner_default(args, name: str):
    """An option given as --NAME / --no-NAME, or else LearnerConfig's default (imported only when
    a command runs, not when the parser is built)."""
    from parlance.learner.agent import LearnerConfig

    return getattr(args, name, getattr(LearnerConfig, name))


def _source(args):
    if args.synthetic is not None:
        from parlance.learner.teacher import SyntheticSource

        return SyntheticSource(separation=args.synthetic)
    from parlance.speech.source import simulation_source

    return simulation_source(args.speech_dir, replay=args.replay)


def _simulate(args) -> int:
    import numpy as np

    from parlance.learner.agent import LearnerConfig
    from parlance.learner.simulation import RunConfig, simulate_runs, summarise

    try:
        config = RunConfig(
            learner=LearnerConfig(frame=args.frame, classifier=args.classifier, em=args.em,
                                  score=args.score, alpha=args.alpha,
                                  action_selection=args.action_selection,
                                  stall_guard=not args.no_stall_guard,
                                  learn_reliability=args.learn_reliability, evidence=args.evidence,
                                  frame_switch=args.frame_switch, null_prior=args.null_prior,
                                  discriminative_focus=args.discriminative_focus,
                                  em_restart=learner_default(args, "em_restart"),
                                  units_gate=learner_default(args, "units_gate")),
            iterations=args.iterations, words_per_meaning=args.words_per_meaning,
            mistakes=args.mistakes, buttons=args.buttons, teacher_frame=args.teacher_frame,
            goal_distance=args.goal_distance)
        config.schedule  # a clear error for a bad --teacher-frame, before any run
        source = _source(args)
        results = simulate_runs(config, source, runs=args.runs, seed=args.seed, jobs=args.jobs)
    except ValueError as e:
        print(f"parlance simulate: {e}", file=sys.stderr)
        return 2
    summary = summarise(results)
    teacher = f" (teacher: {args.teacher_frame})" if args.teacher_frame else ""
    print(f"{args.runs} runs, {args.iterations} iterations, {args.frame}{teacher}, {args.classifier}, "
          f"em={config.learner.em}, score={config.learner.score}, source: {getattr(source, 'name', type(source).__name__)}"
          f"{' (takes replayed)' if getattr(source, 'replay', False) else ''}"
          + (f", goal {args.goal_distance} moves from the start" if args.goal_distance is not None else ""))
    skipped = getattr(source, "skipped", ())
    if skipped:  # unusable takes of the speech database, left out
        from parlance.speech.database import format_skipped

        print(format_skipped(skipped))
    for it, (mean, sem) in summary["q_at"].items():
        print(f"  q(goal) after {it:>4} iterations: {mean:.3f} ± {sem:.3f}")
    for level in ("0.5", "0.9"):
        med = summary["first_above"][level]["median"]
        reached = summary["first_above"][level]["reached"]
        print(f"  iterations until q(goal) > {level}: median {med if med is not None else f'> {args.iterations}'}"
              f" ({reached}/{args.runs} runs got there)")
    print(f"  confidently wrong (another task above 0.9 at the end): {summary['confidently_wrong']}/{args.runs}")
    cal = summary["calibration"]
    precision = "no step" if cal["precision"] is None else f"{cal['precision']:.4f}"
    print(f"  after answer {cal['after']}: precision at {cal['level']} {precision} ({cal['confident_steps']} "
          f"confident steps); runs confidently wrong at some step {cal['confidently_wrong_runs']}/{args.runs}; "
          f"flips {cal['flips']}/{args.runs}")
    print(f"  \"I can't tell yet\" (signals carry no meaning) at the end: "
          f"{np.mean([r.q_unknown[-1] for r in results]):.3f} on average")
    frames = summary.get("frame")
    if frames:
        med = frames["first_above_0.99"]["median"]
        print(f"  q(teacher's frame) at the end: {frames['q_end']:.3f} on average; answers until it is "
              f"> 0.99: median {med if med is not None else f'> {args.iterations}'} "
              f"({frames['first_above_0.99']['reached']}/{args.runs} runs got there)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"config": {**asdict(config), "runs": args.runs, "seed": args.seed,
                                  "source": getattr(source, "name", type(source).__name__),
                                  "speech_dir": args.speech_dir, "replay": args.replay,
                                  "skipped": [s.as_json() for s in skipped]},
                       "summary": summary,
                       "q_true": [r.q_true.tolist() for r in results],
                       "q_top": [r.q_top.tolist() for r in results],
                       "top_goal": [r.top_goal.tolist() for r in results],
                       "q_unknown": [r.q_unknown.tolist() for r in results],
                       "q_frame": [r.q_frame.tolist() for r in results],
                       "q_frames": [{k: v.tolist() for k, v in r.q_frames.items()} for r in results],
                       "goals": [r.goal for r in results], "starts": [r.start for r in results],
                       "mistakes": [r.mistakes.astype(int).tolist() for r in results]},
                      f, indent=1)
    return 0


def _bench(args) -> int:
    from parlance.learner.bench import bench_learner

    from parlance.learner.bench import VARIANTS
    from parlance.learner.frames import get_frame

    sizes = [int(s) for s in args.sizes.split(",")]
    variants = None if args.variants is None else args.variants.split(",")
    unknown = sorted(set(variants or ()) - set(VARIANTS))
    if unknown:
        print(f"parlance bench learner: no variant {', '.join(unknown)}; the variants are "
              f"{', '.join(VARIANTS)}", file=sys.stderr)
        return 2
    rows = bench_learner(sizes, repeats=args.repeats, out=sys.stdout, variants=variants,
                         reference=not args.no_reference, frame=get_frame(args.teacher_frame))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": rows}, f, indent=1)
    return 0
