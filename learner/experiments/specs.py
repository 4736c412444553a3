"""What each experiment of the paper's section III-B runs, and what the paper reports for it.

An :class:`Experiment` is a list of :class:`Curve` s, each one :class:`learner.simulation.RunConfig`
(the fig9 curves are the two phases of one run: a first task, then a new one with the
frozen instruction model). Nothing here runs anything; :mod:`learner.experiments.runner` does.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from parlance.learner.agent import LearnerConfig
from parlance.learner.simulation import RunConfig


@dataclass(frozen=True)
class Curve:
    label: str
    config: RunConfig
    phase: int = 0          # fig9: 0 the first task, 1 the new task taught with the frozen model
    panel: int = 0          # fig7: 0 one-step EM (top), 1 full EM (bottom)
    paper: str = ""         # what the paper reports for this curve, if anything
    measure: str = "goal"   # "goal": q(xi*); "frame": q(the teacher's frame) (runner.MEASURES)


@dataclass(frozen=True)
class Experiment:
    name: str
    title: str
    curves: tuple[Curve, ...]
    paper: str                          # the paper's claim, in its words
    panels: tuple[str, ...] = ("",)
    half_line: bool = True              # the paper draws q = 0.5 on this figure
    reuse: bool = False                 # fig9: the curves are the phases of one run
    table: dict = field(default_factory=dict)   # table1: (classifier, words) -> (mean, std)
    by_distance: bool = False           # goal-distance: plot answers to q > 0.9 against the goal's distance

    @property
    def iterations(self) -> int:
        return max(c.config.iterations for c in self.curves)

    def with_iterations(self, n: int) -> "Experiment":
        """The same experiment with every curve cut (or extended) to ``n`` iterations."""
        return replace(self, curves=tuple(replace(c, config=replace(c.config, iterations=n))
                                          for c in self.curves))


def _cfg(iterations: int, words: int = 1, mistakes: float = 0.0, buttons: float = 0.0,
         teacher_frame: str = "", **learner) -> RunConfig:
    return RunConfig(LearnerConfig(**learner), iterations=iterations, words_per_meaning=words,
                     mistakes=mistakes, buttons=buttons, teacher_frame=teacher_frame)


CLASSIFIER_LABELS = {"gaussian": "Gaussian", "svm": "SVM", "logreg": "Logistic regression"}

# Table I of the paper: mean (std) of q(xi*) after 100 iterations.
PAPER_TABLE1 = {
    ("gaussian", 1): (1.0, 0.1), ("gaussian", 3): (1.0, 0.1), ("gaussian", 6): (0.7, 0.1),
    ("svm", 1): (1.0, 0.0), ("svm", 3): (0.5, 0.4), ("svm", 6): (0.3, 0.4),
    ("logreg", 1): (0.1, 0.1), ("logreg", 3): (0.2, 0.3), ("logreg", 6): (0.2, 0.3),
}


def _table1() -> Experiment:
    curves = tuple(
        Curve(f"{CLASSIFIER_LABELS[c]}, {w} word{'s' if w > 1 else ''}", _cfg(100, words=w, classifier=c),
              paper=f"{PAPER_TABLE1[c, w][0]:.1f} ({PAPER_TABLE1[c, w][1]:.1f}) after 100")
        for c in ("gaussian", "svm", "logreg") for w in (1, 3, 6))
    return Experiment(
        "table1", "Table I: q(ξ*) after 100 iterations, by classifier and words per meaning",
        curves, "The Gaussian classifier has overall better results with less variance; SVM is best "
        "with one word per meaning; logistic regression performs badly.", table=PAPER_TABLE1)


def _fig4() -> Experiment:
    curves = tuple(Curve(CLASSIFIER_LABELS[c], _cfg(200, classifier=c), paper="q > 0.5 by 200")
                   for c in ("gaussian", "svm", "logreg"))
    return Experiment(
        "fig4", "Fig. 4: classifiers (feedback, one word per meaning, ε-greedy)", curves,
        "After 200 iterations all three methods have learned the task (q > 0.5); logistic "
        "regression gives the worst convergence rate and variance.")


def _selection(name: str, frame: str, iterations: int, claim: str) -> Experiment:
    curves = (Curve("ε-greedy", _cfg(iterations, frame=frame)),
              Curve("random", _cfg(iterations, frame=frame, action_selection="random")))
    what = "feedback" if frame == "feedback" else "guidance, 4 meanings"
    return Experiment(name, f"Fig. {name[-1]}: ε-greedy vs random action selection ({what})", curves, claim)


def _fig7() -> Experiment:
    curves = tuple(
        Curve(f"{'one-step' if em == 'none' else 'full EM'}, {int(p * 100)}% mistakes",
              _cfg(200, mistakes=p, em=em), panel=int(em == "full"))
        for em in ("none", "full") for p in (0.0, 0.1, 0.2, 0.3, 0.4))
    return Experiment(
        "fig7", "Fig. 7: teacher mistakes, one-step vs full EM (feedback, one word per meaning)", curves,
        "Full EM enables the agent to learn the task faster facing teaching mistakes.",
        panels=("one-step EM", "full EM"))


def _fig8() -> Experiment:
    curves = (Curve("known buttons only", _cfg(250, buttons=0.5, use_words=False)),
              Curve("unknown words only", _cfg(250, buttons=0.5, use_buttons=False)),
              Curve("both", _cfg(250, buttons=0.5)))
    return Experiment(
        "fig8", "Fig. 8: known buttons, unknown words, or both (the teacher alternates at random)",
        curves, "Learning from known feedback is faster than with unknown; using both leads to "
        "slightly better performance than known only.")


def _fig9() -> Experiment:
    curves = (Curve("first task, unknown words", _cfg(100), phase=0, paper="about 100 iterations"),
              Curve("new task, classifier reused", _cfg(100), phase=1, paper="about 30 iterations"))
    return Experiment(
        "fig9", "Fig. 9: reusing the learnt classifier for a new task", curves,
        "In the first run it takes about 100 iterations to learn the task; reusing the frozen "
        "classifier of the best hypothesis, a new task is learnt in about 30.", reuse=True)


STRATEGY_LABELS = {"random": "random", "egreedy": "ε-greedy", "uncertainty": "uncertainty"}


def _active() -> Experiment:
    """Active teaching (issue 10): the three strategies on the same runs, per teaching case,
    and the 6-word case of Table I."""
    cases = (("feedback words", {}), ("guidance words", {"frame": "guidance"}),
             ("buttons only", {"buttons": 1.0, "use_words": False}))
    def strategy(s: str, options: dict) -> dict:  # buttons only: ε-greedy itself, not KNOWN_SELECTION
        return {"action_selection": s, **({"known_selection": None} if s == "egreedy" and "buttons" in options else {})}

    curves = tuple(Curve(f"{case}, {STRATEGY_LABELS[s]}", _cfg(100, **options, **strategy(s, options)), panel=p)
                   for p, (case, options) in enumerate(cases) for s in STRATEGY_LABELS)
    curves += tuple(Curve(f"feedback, 6 words, {STRATEGY_LABELS[s]}", _cfg(100, words=6, action_selection=s),
                          panel=3) for s in ("egreedy", "uncertainty"))
    return Experiment(
        "active", "Active teaching: random, ε-greedy and uncertainty action selection", curves,
        "(not in the paper) A robot that chooses moves whose answers tell it the most learns "
        "from fewer answers.", panels=tuple(c for c, _ in cases) + ("feedback, 6 words per meaning",))


def _active_reuse() -> Experiment:
    """The second task with the reused (frozen) word model, by strategy; the first task is
    taught with ε-greedy. The runner draws each second-task curve its own new task."""
    curves = (Curve("first task, ε-greedy", _cfg(100), phase=0),) + tuple(
        Curve(f"second task, reused words, {STRATEGY_LABELS[s]}", _cfg(100, action_selection=s), phase=1)
        for s in STRATEGY_LABELS)
    return Experiment(
        "active-reuse", "Active teaching: a second task with the reused word model, by strategy", curves,
        "(not in the paper) With words already known, informative moves should pay most.", reuse=True)


def _frame() -> Experiment:
    """Issue 24: the frame inferred with the task, against the same runs (start, goal, words)
    with the frame known; per teacher's frame a panel: q(xi*) known and inferred, q(the
    teacher's frame) of the inferred runs, and the q of the most likely task when it is a wrong
    one (each a measure of the same runs as its q(xi*) curve)."""
    curves = ()
    for p, frame in enumerate(("feedback", "guidance")):
        known, inferred = _cfg(100, frame=frame), _cfg(100, frame="auto", teacher_frame=frame)
        for how, config in (("known", known), ("inferred", inferred)):
            curves += (Curve(f"{frame}, frame {how}: q(ξ*)", config, panel=p),
                       Curve(f"{frame}, frame {how}: q(wrong top task)", config, panel=p, measure="wrong"))
        curves += (Curve(f"{frame}, frame inferred: q({frame})", inferred, panel=p, measure="frame"),)
    return Experiment(
        "frame", "The frame inferred with the task (issue 24): q(ξ*) and q(true frame)", curves,
        "(not in the paper, which leaves the frame known: II-A) A robot that is not told how the "
        "teacher teaches finds out, and learns the task in not many more answers.",
        panels=("feedback teacher", "guidance teacher"))


DISTANCES = (0, 1, 2, 3, 4, None)   # None: a goal drawn at random, as everywhere else
DISTANCE_SELECTIONS = (("ε-greedy, no stall guard", dict(action_selection="egreedy", stall_guard=False)),
                       ("ε-greedy", dict(action_selection="egreedy")),
                       ("uncertainty", dict(action_selection="uncertainty")),
                       ("separate", dict(action_selection="separate")))


def distance_label(selection: str, distance: int | None) -> str:
    return f"{selection}, {'random goal' if distance is None else f'goal {distance} moves away'}"


def _goal_distance() -> Experiment:
    """Goals near the start (issue 21): a goal at the start (0) or a few moves away is where
    the robot stalled; each selection against the goal's distance, feedback, one word each."""
    curves = tuple(Curve(distance_label(label, d), replace(_cfg(150, **options), goal_distance=d), panel=p)
                   for p, (label, options) in enumerate(DISTANCE_SELECTIONS) for d in DISTANCES)
    return Experiment(
        "goal-distance", "Goals near the start: answers to q(ξ*) > 0.9 against the goal's distance "
        "(feedback, one word per meaning)", curves,
        "(not in the paper) A goal at or next to the start should be learnt in about as many "
        "answers as a goal drawn at random (issue 21: ≤ 1.2 × its median).",
        panels=tuple(label for label, _ in DISTANCE_SELECTIONS), by_distance=True)


EXPERIMENTS: dict[str, Experiment] = {e.name: e for e in (
    _table1(), _fig4(),
    _selection("fig5", "feedback", 200, "ε-greedy learns faster, with less variance, than random."),
    _selection("fig6", "guidance", 300, "Guidance is learnt too, in more iterations than feedback; "
               "ε-greedy learns faster than random."),
    _fig7(), _fig8(), _fig9(), _active(), _active_reuse(), _frame(), _goal_distance())}

NAMES = tuple(EXPERIMENTS)


def get_experiment(name: str) -> Experiment:
    try:
        return EXPERIMENTS[name]
    except KeyError:
        raise ValueError(f"unknown experiment '{name}': use one of {', '.join(NAMES)} or all") from None
