"""A scripted teacher that teaches a running Parlance server through its HTTP API.

It knows its secret goal, looks at each action the robot performs, decides what a perfect
teacher means (``learner.frames.intended_meaning``) and answers with a recording of its word
for that meaning from a speech database (or with the frame's button). The benchmark
(`parlance bench server`) and the end-to-end tests use it; it is a client, like the page.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import httpx
import numpy as np

from parlance.learner.frames import FRAMES, intended_meaning
from parlance.learner.planning import optimal_actions
from parlance.learner.world import ACTIONS, default_world

WORDS = {
    "feedback": {"correct": "good", "wrong": "bad"},
    "guidance": {"left": "west", "right": "east", "grasp": "take", "release": "drop"},
}
"""The teacher's private vocabulary: a word per meaning, deliberately not the meaning's name."""


@dataclass
class Lesson:
    """What one teaching run did."""

    sessions: list[dict] = field(default_factory=list)
    """The session after every answer (the last one is the final state)."""
    seconds: list[float] = field(default_factory=list)
    """Time from instruction POST to response, per answer."""

    @property
    def last(self) -> dict:
        return self.sessions[-1]


class ScriptedTeacher:
    """Teaches ``goal`` in ``frame``. ``speak``: answer with recordings (needs ``database``);
    ``press``: answer with the frame's button; both may be on (then both are sent)."""

    def __init__(self, client: httpx.Client, frame: str, goal: int, *, database=None,
                 words: dict[str, str] | None = None, speak: bool = True, press: bool = False,
                 seed: int = 0):
        self.client, self.frame, self.goal = client, FRAMES[frame], int(goal)
        self.speak, self.press = speak, press
        self.rng = np.random.default_rng(seed)
        self.optimal_for_goal = optimal_actions(default_world())[self.goal]
        self.words = dict(words or WORDS[frame])
        self.takes: dict[str, list[tuple[str, bytes]]] = {}
        if speak:
            if database is None:
                raise ValueError("a speaking teacher needs a speech database")
            for meaning, word in self.words.items():
                self.takes[meaning] = [(p.name, p.read_bytes()) for p in database.recordings(word)]

    def meaning(self, session: dict) -> str:
        """What a perfect teacher of the goal means about the session's pending action."""
        j = intended_meaning(self.frame, self.optimal_for_goal, session["previous_state"]["index"],
                             ACTIONS.index(session["action"]), session["state"]["index"], self.rng)
        return self.frame.meanings[j]

    def answer(self, session: dict) -> tuple[httpx.Response, float]:
        """POST the answer to the session's pending step; (response, seconds it took)."""
        meaning = self.meaning(session)
        data = {"step": str(session["step"])}
        files = None
        if self.press:
            data["button"] = meaning
        if self.speak:
            takes = self.takes[meaning]
            name, content = takes[int(self.rng.integers(len(takes)))]
            files = {"audio": (name, content, "audio/flac")}
        t = time.perf_counter()
        response = self.client.post(f"/api/sessions/{session['id']}/instructions", data=data,
                                    files=files)
        return response, time.perf_counter() - t

    def teach(self, session: dict, *, until: float | None = 0.9, max_steps: int = 300) -> Lesson:
        """Answer step after step until the secret goal's probability reaches ``until`` (None:
        always ``max_steps`` answers)."""
        lesson = Lesson()
        for _ in range(max_steps):
            response, seconds = self.answer(session)
            response.raise_for_status()
            session = response.json()
            lesson.sessions.append(session)
            lesson.seconds.append(seconds)
            if until is not None and session["belief"]["top"][0]["goal"]["index"] == self.goal \
                    and session["belief"]["confidence"] >= until:
                break
        return lesson
