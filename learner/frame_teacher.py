"""Simulated teachers whose frame the learner is not told (issue 24): one frame throughout, or
a teacher who changes the way they teach part-way ("feedback:40,guidance": feedback for the
first 40 answers, then guidance).

A teacher who changes frame uses other words in the new one (nobody says "left" to mean
"correct"), so the words are drawn for the meanings of every frame they will use, distinct
across frames. A one-frame teacher draws exactly the words a known-frame run of that frame
draws (:func:`vocabulary_frame`), so that known and inferred frame compare on the same words.
"""

from __future__ import annotations

import numpy as np

from parlance.learner.frames import Frame, get_frame
from parlance.learner.teacher import FreshTakes, SimulatedTeacher


def parse_schedule(spec: str) -> tuple[tuple[str, int | None], ...]:
    """``"guidance"`` or ``"feedback:40,guidance"`` -> ((frame, answers in it or None), ...):
    every part but the last names how many answers the teacher gives in that frame."""
    parts = [p.strip() for p in spec.split(",")]
    schedule = []
    for k, part in enumerate(parts):
        name, _, count = part.partition(":")
        get_frame(name)  # a clear error for an unknown frame
        last = k == len(parts) - 1
        if last and count:
            raise ValueError(f"the last frame of '{spec}' lasts to the end: give it no count")
        if not last:
            if not count.isdigit() or int(count) < 1:
                raise ValueError(f"'{part}' in '{spec}': every frame but the last needs a count "
                                 "of answers, e.g. feedback:40,guidance")
        schedule.append((name, None if last else int(count)))
    if len({name for name, _ in schedule}) != len(schedule):
        raise ValueError(f"'{spec}' names a frame twice")
    return tuple(schedule)


def vocabulary_frame(schedule: tuple[tuple[str, int | None], ...]) -> Frame:
    """The meanings the teacher's words cover: one frame's, or every scheduled frame's."""
    if len(schedule) == 1:
        return get_frame(schedule[0][0])
    meanings = tuple(m for name, _ in schedule for m in get_frame(name).meanings)
    return Frame("+".join(name for name, _ in schedule), meanings, n_codes=0)


class ScheduledTeacher:
    """A :class:`learner.teacher.SimulatedTeacher` per scheduled frame, each in its turn."""

    def __init__(self, schedule, optimal_for_goal: np.ndarray, words: dict[str, tuple[str, ...]],
                 source, mistakes: float = 0.0, buttons: float = 0.0, takes: FreshTakes | None = None):
        self.schedule = tuple(schedule)
        self.takes = FreshTakes(source) if takes is None else takes  # one voice: no take twice across frames
        self.teachers = [SimulatedTeacher(get_frame(name), optimal_for_goal,
                                          {m: words[m] for m in get_frame(name).meanings},
                                          source, mistakes=mistakes, buttons=buttons, takes=self.takes)
                         for name, _ in self.schedule]
        self.answers = 0

    def frame_at(self, answer: int) -> Frame:
        """The frame of answer ``answer`` (0-based)."""
        end = 0
        for teacher, (_, count) in zip(self.teachers, self.schedule):
            if count is None or answer < end + count:
                return teacher.frame
            end += count
        raise AssertionError("the last frame has no end")

    def answer(self, state: int, action: int, next_state: int, rng: np.random.Generator):
        frame = self.frame_at(self.answers)
        teacher = next(t for t in self.teachers if t.frame == frame)
        self.answers += 1
        return teacher.answer(state, action, next_state, rng)
