"""A truthful teacher who speaks recorded words and never says a take twice, for tests that teach
a whole session with words: the page's hands-free test (tests/webui/test_goal_at_start.py) and
its service-level twin (tests/server/test_goal_at_start.py) teach with the same one.

It says the word of what a perfect teacher of its goal means about the robot's last move
(`server.cli.scripted.ScriptedTeacher`'s meaning, and its private words unless told others),
and for the k-th time it says a word, take k of the shipped speaker: the shipped
recordings first (takes 0-11, `speech/data/database/`), then the same speaker's further takes,
made by the recipe that made those (`speech.synthesis.take_flac`, espeak-ng and sox). A real
teacher never says a word the same way twice; a replayed take would make the robot confidently
wrong (docs/design.md).
"""

from __future__ import annotations

from collections import Counter

from parlance.server.cli.scripted import WORDS, ScriptedTeacher
from parlance.speech.database import shipped_database_dir


_MADE: dict[tuple[str, int], bytes] = {}
"""The takes made so far in this test run (each costs espeak-ng and sox)."""


class FreshTakes:
    """Take k of a word for its k-th use, as FLAC bytes."""

    def __init__(self) -> None:
        self.used: Counter[str] = Counter()

    def next(self, word: str) -> bytes:
        k = self.used[word]
        self.used[word] += 1
        shipped = shipped_database_dir() / word / f"{word}-{k:02d}.flac"
        if shipped.exists():
            return shipped.read_bytes()
        if (word, k) not in _MADE:
            from parlance.speech.synthesis import take_flac

            _MADE[word, k] = take_flac(word, k)
        return _MADE[word, k]


class TruthfulSpeaker:
    """Teaches ``goal`` in ``frame`` with words only (``words``: meaning -> word, by default the
    scripted teacher's); :meth:`take_for` is the recording of its answer to a session's pending
    move (the API's Session, as a dict), :meth:`again` another take of the word it just said."""

    def __init__(self, goal: int, frame: str = "feedback", seed: int = 0,
                 words: dict[str, str] | None = None) -> None:
        self.goal = int(goal)
        self.words = dict(words or WORDS[frame])
        self._script = ScriptedTeacher(None, frame, goal, speak=False, seed=seed)
        self.takes = FreshTakes()
        self.said: list[str] = []

    def take_for(self, session: dict) -> bytes:
        word = self.words[self._script.meaning(session)]
        self.said.append(word)
        return self.takes.next(word)

    def again(self) -> bytes:
        """The last word once more, as a new take (a person asked to say it again)."""
        return self.takes.next(self.said[-1])


def q_of(session: dict, goal: int) -> float:
    """The goal's probability as the session shows it (0 when it is not among the top goals,
    which are all that a view carries: then it is below the fifth, far from 0.9)."""
    return next((t["p"] for t in session["belief"]["top"] if t["goal"]["index"] == goal), 0.0)
