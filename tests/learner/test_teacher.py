"""learner/teacher.py: the simulated teacher never says the same take twice in a run."""

import numpy as np
import pytest

from parlance.learner.agent import LearnerConfig
from parlance.learner.simulation import RunConfig, run
from parlance.learner.teacher import FreshTakes, OutOfTakes, SyntheticSource


class FiniteTakes:
    """A few distinct takes per word, as a speech database holds them (small, for tests)."""

    def __init__(self, takes: int, replay: bool = False, seed: int = 0):
        self.words = SyntheticSource().words
        rng = np.random.default_rng(seed)
        self._takes = {w: rng.normal(size=(takes, 20)) + 3 * i for i, w in enumerate(self.words)}
        self.replay = replay

    def takes_of(self, word):
        return self._takes[word]

    def draw(self, word, rng):
        takes = self._takes[word]
        return takes[rng.integers(len(takes))].copy()


def spoken_signals(config, source, seed, **kwargs):
    signals = []
    result = run(config, source, np.random.default_rng(seed),
                 each_step=lambda learner, step: signals.append(step[3]), **kwargs)
    return result, [s for s in signals if s is not None]


def test_no_signal_comes_back_within_a_run():
    source = FiniteTakes(takes=60)
    result, signals = spoken_signals(RunConfig(LearnerConfig(em="none"), iterations=60), source, seed=1)
    assert len(signals) == 60
    assert len({s.tobytes() for s in signals}) == 60                     # all distinct
    every_take = {t.tobytes() for w in source.words for t in source.takes_of(w)}
    assert all(s.tobytes() in every_take for s in signals)              # each one a take of the source


def test_the_draws_are_the_run_generators():
    config = RunConfig(LearnerConfig(em="none"), iterations=20)
    a = spoken_signals(config, FiniteTakes(takes=30), seed=2)[1]
    b = spoken_signals(config, FiniteTakes(takes=30), seed=2)[1]
    c = spoken_signals(config, FiniteTakes(takes=30), seed=3)[1]
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_a_teacher_who_would_have_to_replay_a_take_stops_with_a_message():
    config = RunConfig(LearnerConfig(em="none"), iterations=40)
    with pytest.raises(OutOfTakes, match=r"all 3 takes of 'word\d\d'.*--replay"):
        run(config, FiniteTakes(takes=3), np.random.default_rng(0))


def test_a_source_that_allows_replays_is_drawn_with_replacement_as_before():
    source = FiniteTakes(takes=3, replay=True)
    result, signals = spoken_signals(RunConfig(LearnerConfig(em="none"), iterations=40), source, seed=0)
    assert len(signals) == 40 and len({s.tobytes() for s in signals}) <= 6  # 2 words x 3 takes
    takes, rng, twin = FreshTakes(source), np.random.default_rng(5), np.random.default_rng(5)
    assert all(np.array_equal(takes.draw("word00", rng), source.draw("word00", twin)) for _ in range(10))


def test_a_second_session_of_the_same_teacher_says_none_of_the_first_sessions_takes():
    source, config = FiniteTakes(takes=80), RunConfig(LearnerConfig(em="none"), iterations=30)
    first, said_first = spoken_signals(config, source, seed=4)
    left = first.takes.copy()
    second, said_second = spoken_signals(config, source, seed=5, words=first.words, takes=left)
    assert not {s.tobytes() for s in said_first} & {s.tobytes() for s in said_second}
    word = first.words["correct"][0]
    assert left.spoken(word) == first.takes.spoken(word) + sum(
        any(np.array_equal(s, t) for t in source.takes_of(word)) for s in said_second)


def test_an_endless_source_draws_a_new_signal_every_time():
    takes, rng = FreshTakes(SyntheticSource()), np.random.default_rng(0)
    drawn = {takes.draw("word00", rng).tobytes() for _ in range(500)}
    assert len(drawn) == 500 and takes.spoken("word00") == 0
