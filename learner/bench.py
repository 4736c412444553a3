"""`parlance bench learner`: one learner update (a new step in, updated q out), vectorised
engine against the plain reference loop, for histories of m steps (median, mean and max over a
whole cycle of focused EM's refreshes, see :func:`learner.posterior.refresh_point`); and the choice of the next
action by active teaching (``selection-uncertainty``, ``selection-separate``, and ``selection-guard``
the stall guard's most separating move) on the full-EM belief after each update."""

from __future__ import annotations

import time

import numpy as np

from parlance.learner import active, separation
from parlance.learner.agent import AUTO_SCORE, Learner, LearnerConfig
from parlance.learner.frame_posterior import FramePosterior
from parlance.learner.frames import FEEDBACK, FRAMES, Frame
from parlance.learner.posterior import TaskPosterior, refresh_point
from parlance.learner.reference import ReferencePosterior
from parlance.learner.teacher import SimulatedTeacher, SyntheticSource, assign_words

VARIANTS = {
    "gaussian-onestep": dict(em="none", score="batch"),
    "gaussian-em": dict(em="full", score="batch"),
    "gaussian-prequential": dict(em="none", score="prequential"),
    "units": dict(em="none", score="units"),  # learner.posterior.units: no reference loop
    "gaussian-em-restart": dict(em="full", score="batch", em_restart=True),  # .posterior.batch: no reference loop
    "gaussian-em-default": dict(em="full", score="batch", em_restart=LearnerConfig.em_restart,
                                units_gate=LearnerConfig.units_gate),  # gaussian-em with LearnerConfig's restart and gate: no reference loop
}
NO_REFERENCE = ("units", "gaussian-em-restart", "gaussian-em-default")


def teaching_history(n_steps: int, seed: int = 0, frame: Frame = FEEDBACK) -> tuple[list[tuple], int]:
    """A realistic history: an epsilon-greedy learner taught in ``frame`` with one synthetic word per meaning."""
    rng = np.random.default_rng(seed)
    source = SyntheticSource(seed=seed)
    learner = Learner(LearnerConfig(frame=frame.name, em="none", score="prequential"))
    goal, state = int(rng.integers(624)), int(rng.integers(624))
    teacher = SimulatedTeacher(frame, learner.optimal[goal], assign_words(frame, source.words, 1, rng), source)
    steps = []
    for _ in range(n_steps):
        action = learner.choose_action(state, rng)
        nxt = int(learner.world.next_state[state, action])
        answer = teacher.answer(state, action, nxt, rng)
        learner.observe(state, action, nxt, answer.signal, answer.button)
        steps.append((state, action, nxt, answer.signal, None))
        state = nxt
    return steps, goal


def _refresh_gap(m: int) -> int:
    """Steps from m to the second refresh of focused EM after it: timing them all covers a whole
    cycle, the steps where every class runs full EM included (their cost is in the mean and max)."""
    first = next(n for n in range(m + 1, 4 * m + 100) if refresh_point(n) == n)
    second = next(n for n in range(first + 1, 4 * m + 200) if refresh_point(n) == n)
    return second - m


def _timed(f) -> float:
    t = time.perf_counter()
    f()
    return (time.perf_counter() - t) * 1e3


def bench_learner(sizes: list[int], repeats: int = 5, out=None, variants: list[str] | None = None,
                  reference: bool = True, frame: Frame = FEEDBACK) -> list[dict]:
    """``frame``: the history's teacher's, which every row but the frame-inferred ones knows."""
    from threadpoolctl import threadpool_limits

    from parlance.learner.posterior import reliability

    reliability.warm_up()   # the report's compiled loops, loaded as the server does at start-up
    sizes = sorted(sizes)
    timed = {m: max(repeats, _refresh_gap(m)) for m in sizes}
    steps, _ = teaching_history(sizes[-1] + timed[sizes[-1]] + 1, frame=frame)
    optimal = Learner().optimal
    rows = []
    with threadpool_limits(1):
        for name, options in VARIANTS.items():
            if variants is not None and name not in variants:
                continue
            fast = TaskPosterior(optimal, frame, **options)
            done = 0
            for m in sizes:
                while done < m:
                    fast.add_step(*steps[done])
                    done += 1
                fast.log_likelihood()
                times, queries = [], []
                for _ in range(timed[m]):
                    times.append(_timed(lambda: (fast.add_step(*steps[done]), fast.log_likelihood())))
                    if name in ("gaussian-em", "gaussian-em-default"):  # what the server asks after each answer (pure)
                        queries.append(_timed(lambda: (fast.reliability(), fast.mistake_probabilities())))
                    done += 1
                ref_ms = (_reference_ms(optimal, frame, options, steps, done, fast)
                          if reference and name not in NO_REFERENCE else None)
                fast_ms = float(np.median(times))
                row = {"variant": name, "m": m, "fast_ms": round(fast_ms, 3),
                       "mean_ms": round(float(np.mean(times)), 3), "max_ms": round(float(np.max(times)), 3),
                       "steps_timed": len(times), "classes": int(fast.n_classes)}
                if ref_ms is not None:
                    row.update(reference_ms=round(ref_ms, 1), ratio=round(ref_ms / fast_ms, 1))
                rows.append(row)
                if out is not None:
                    against = ("" if ref_ms is None else
                               f"  reference {ref_ms:9.1f} ms  x{row['ratio']:7.1f}")
                    print(f"{name:22s} m={m:4d}  fast {fast_ms:8.2f} ms (mean {row['mean_ms']:7.2f}, max "
                          f"{row['max_ms']:7.2f} over {len(times)} steps){against}  "
                          f"({row['classes']} classes)", file=out, flush=True)
                if queries:
                    rows.append(_reliability_row(queries, fast_ms, m, out, name))
                if name == "gaussian-em":
                    for selection in SELECTIONS:
                        rows.append(_selection_row(fast, steps[done - 1][2], m, fast_ms, repeats, out, selection))
        if variants is None or "gaussian-em" in variants:
            rows += _auto_rows(steps, sizes, timed, optimal, frame, out)
    return rows


def _reference_ms(optimal, frame: Frame, options: dict, steps, done: int, fast: TaskPosterior) -> float:
    """The plain reference's time for the same update: it gets the same history and the state a
    step needs (the prequential running sums; with a warm start, EM's weights), then refits every
    hypothesis from scratch. Only its time is used here: the tests check that both give the same q."""
    ref = ReferencePosterior(optimal, frame, **options)
    ref.steps = list(steps[: done - 1])  # the history, without replaying EM on it
    if ref._warm:
        ref.weights = [fast.em_weights()[fast.class_of[k]].T[: fast.n_learnt - 1].copy()
                       for k in range(len(optimal))]
    if options["score"] == "prequential":
        ref._scored = done - 1

    def update():  # warm-started EM already runs inside add_step
        ref.add_step(*steps[done - 1])
        if not ref._warm:
            ref.log_likelihood()

    return _timed(update)


def _reliability_row(queries: list[float], update_ms: float, m: int, out, of: str = "gaussian-em") -> dict:
    """The teacher's reliability and the answers' mistake probabilities, asked after each timed
    update of ``of`` (the first ask at a step count does the work)."""
    query_ms = float(np.median(queries))
    label = "reliability-query" + of.removeprefix("gaussian-em")
    row = {"variant": label, "m": m, "fast_ms": round(query_ms, 3),
           "max_ms": round(float(np.max(queries)), 3), "step_ms": round(update_ms + query_ms, 3)}
    if out is not None:
        print(f"{label:22s} m={m:4d}  query {query_ms:6.2f} ms (max {row['max_ms']:7.2f})  "
              f"update + query {row['step_ms']:7.2f} ms", file=out, flush=True)
    return row


def _auto_rows(steps, sizes, timed, optimal, known: Frame, out) -> list[dict]:
    """Full EM with the frame inferred (:class:`learner.frame_posterior.FramePosterior`: one
    posterior per frame) on gaussian-em's history (taught in ``known``), timed step by step in one
    loop with what it is measured against: the known frame (gaussian-em's update again, so the
    ratio is of interleaved times; issue 24: at most 2.5x) and every frame's posterior on its
    own, whose sum is what inferring the frame costs if the frames do not share work. Row
    ``gaussian-em-auto-own-focus``: the same with each frame's own focus (``focus_across_frames``
    off, as on main from a8a8935 to stop 26). Row ``auto-default``: the frame inferred as the app
    runs it (``AUTO_SCORE``: prequential, no EM), against the known frame's default."""
    options = dict(em="full", score="batch")
    beliefs = {"known": TaskPosterior(optimal, known, **options),
               **{f"alone-{name}": TaskPosterior(optimal, frame, **options)
                  for name, frame in FRAMES.items() if frame != known},
               "gaussian-em-auto": FramePosterior(optimal, FRAMES, **options),
               "gaussian-em-auto-own-focus": FramePosterior(optimal, FRAMES, focus_across_frames=False,
                                                            **options),
               "auto-default": FramePosterior(optimal, FRAMES, **AUTO_SCORE)}
    rows, done = [], 0
    for m in sizes:
        while done < m:
            for belief in beliefs.values():  # a frame posterior scores each step as it comes
                belief.add_step(*steps[done])
            done += 1
        times = {name: [] for name in beliefs}
        for belief in beliefs.values():
            belief.posterior()
        for _ in range(timed[m]):
            for name, belief in beliefs.items():
                times[name].append(_timed(lambda: (belief.add_step(*steps[done]), belief.posterior())))
            done += 1
        median = {name: float(np.median(t)) for name, t in times.items()}
        alone = median["known"] + sum(v for k, v in median.items() if k.startswith("alone-"))
        for name in ("gaussian-em-auto", "gaussian-em-auto-own-focus", "auto-default"):
            fast_ms, belief = median[name], beliefs[name]
            row = {"variant": name, "m": m, "fast_ms": round(fast_ms, 3),
                   "mean_ms": round(float(np.mean(times[name])), 3),
                   "max_ms": round(float(np.max(times[name])), 3), "steps_timed": len(times[name]),
                   "known_frame_ms": round(median["known"], 3),
                   "ratio_to_known": round(fast_ms / median["known"], 2),
                   "frames_alone_ms": round(alone, 3), "ratio_to_frames_alone": round(fast_ms / alone, 2),
                   "classes": {f: int(tp.n_classes) for f, tp in belief.by_frame.items()}}
            rows.append(row)
            if out is not None:
                classes = "+".join(str(c) for c in row["classes"].values())
                print(f"{name:24s} m={m:4d}  fast {fast_ms:8.2f} ms (mean {row['mean_ms']:7.2f}, max "
                      f"{row['max_ms']:7.2f} over {len(times[name])} steps)  x{row['ratio_to_known']:.2f} "
                      f"the known frame ({median['known']:.2f} ms), x{row['ratio_to_frames_alone']:.2f} "
                      f"the frames alone ({alone:.2f} ms)  ({classes} classes)", file=out, flush=True)
    return rows


def _uncertainty(q, belief, state, next_state):
    return int(np.argmax(active.move_values(q, belief, next_state)[state]))


def _separate(q, belief, state, next_state):
    from parlance.learner.selection import separating_values

    return int(np.argmax(separating_values(q, belief)[state]))


def _guard(q, belief, state, next_state):
    """The stall guard's move (when it fires): the most separating move."""
    return separation.most_separating(q, belief, state, np.random.default_rng(0))


SELECTIONS = {"uncertainty": _uncertainty, "separate": _separate, "guard": _guard}


def _selection_row(belief: TaskPosterior, state: int, m: int, update_ms: float, repeats: int, out,
                   selection: str = "uncertainty") -> dict:
    """One strategy's work for one choice (the value of every move, then the best one), timed
    on its own and beside the update it follows. It is timed whatever the belief's confidence
    (a confident robot only follows its most likely goal, which costs nothing)."""
    next_state = Learner().world.next_state
    posterior = belief.posterior()
    diffuse = np.full(len(posterior), posterior.sum() / len(posterior))  # the worst case: no task ruled out

    def choose(q):
        return SELECTIONS[selection](q, belief, state, next_state)

    choose(diffuse)  # the question tables are built once per process
    select_ms = float(np.median([_timed(lambda: choose(posterior)) for _ in range(repeats)]))
    diffuse_ms = float(np.median([_timed(lambda: choose(diffuse)) for _ in range(repeats)]))
    row = {"variant": f"selection-{selection}", "m": m, "fast_ms": round(select_ms, 3),
           "diffuse_ms": round(diffuse_ms, 3), "step_ms": round(update_ms + select_ms, 3),
           "classes": int(belief.n_classes), "top_mass": round(float(posterior.max()), 3)}
    if out is not None:
        print(f"{'selection-' + selection:22s} m={m:4d}  choice {select_ms:6.2f} ms  (diffuse belief "
              f"{diffuse_ms:6.2f} ms)  update + choice {row['step_ms']:7.2f} ms", file=out, flush=True)
    return row

