"""Fixed histories through TaskPosterior, every query after every step, printed as hashes: run in
two trees (main, and main with a speed-up) and diff the output to show the numbers are the same
bit for bit (the histories are made by the first run and kept in HIST, so both trees read them).

    .venv/bin/python docs/results/emspeed/identical.py > identical-<commit>.txt
"""
import hashlib
import os
import pickle
import sys

import numpy as np
from threadpoolctl import threadpool_limits
from parlance.learner.agent import Learner
from parlance.learner.frames import FEEDBACK, GUIDANCE
from parlance.learner.posterior import TaskPosterior
from parlance.learner.teacher import SimulatedTeacher, SyntheticSource, assign_words

HIST = os.environ.get("HIST", "/tmp/parlance-identical-histories.pkl")

def history(frame, n, seed, mistakes=0.0, buttons=0.0, per_meaning=1):
    rng = np.random.default_rng(seed)
    source = SyntheticSource(seed=seed, separation=2.0)
    learner = Learner()
    goal, state = int(rng.integers(624)), int(rng.integers(624))
    words = assign_words(frame, source.words, per_meaning, rng)
    steps = []
    for _ in range(n):
        action = int(rng.integers(4)) if rng.random() < 0.3 else int(np.argmax(learner.optimal[goal][state])) if rng.random() < 0.5 else int(rng.integers(4))
        nxt = int(learner.world.next_state[state, action])
        codes = frame.codes(learner.optimal[goal:goal+1], state, action, nxt)[0]
        table = frame.code_table(0.0)[codes]
        meaning = int(rng.choice(len(table), p=table / table.sum()))
        if rng.random() < mistakes:
            meaning = int(rng.choice([j for j in range(len(table)) if j != meaning]))
        sig = source.draw(words[frame.meanings[meaning]][0], rng)
        r = rng.random()
        if r < buttons / 2:
            steps.append((state, action, nxt, None, meaning))
        elif r < buttons:
            steps.append((state, action, nxt, sig, meaning))
        else:
            steps.append((state, action, nxt, sig, None))
        state = nxt
    return steps

CASES = {
    "fb": (FEEDBACK, dict(), dict(n=160, seed=1)),
    "fb-unamb": (FEEDBACK, dict(start="unambiguous"), dict(n=160, seed=2, mistakes=0.1)),
    "fb-buttons": (FEEDBACK, dict(start="unambiguous"), dict(n=130, seed=3, buttons=0.4)),
    "fb-learnrel": (FEEDBACK, dict(start="unambiguous", learn_reliability=True), dict(n=130, seed=4, mistakes=0.2, buttons=0.2)),
    "gd": (GUIDANCE, dict(start="unambiguous"), dict(n=130, seed=5, mistakes=0.1)),
    "gd-learnrel": (GUIDANCE, dict(start="unambiguous", learn_reliability=True), dict(n=110, seed=6, buttons=0.3, mistakes=0.1)),
    "fb-z-nonull": (FEEDBACK, dict(null=False), dict(n=110, seed=7)),
    "fb-untied": (FEEDBACK, dict(model_params={"tied": False}), dict(n=80, seed=8)),
    "fb-warm": (FEEDBACK, dict(warm_start=True), dict(n=80, seed=9)),
    "fb-onestep": (FEEDBACK, dict(em="none"), dict(n=80, seed=10)),
}

if __name__ == "__main__":
    only = sys.argv[1].split(",") if len(sys.argv) > 1 else list(CASES)
    if os.path.exists(HIST):
        hists = pickle.load(open(HIST, "rb"))
    else:
        hists = {k: history(f, **h) for k, (f, _, h) in CASES.items()}
        pickle.dump(hists, open(HIST, "wb"))
    optimal = Learner().optimal
    digest = lambda a: hashlib.sha256(np.ascontiguousarray(np.asarray(a, float)).tobytes()).hexdigest()[:16]
    with threadpool_limits(1):
        for name in only:
            frame, opts, _ = CASES[name]
            tp = TaskPosterior(optimal, frame, **opts)
            out = {}
            for i, s in enumerate(hists[name]):
                tp.add_step(*s)
                rows = dict(ll=tp.log_likelihood(), nll=tp.null_log_likelihood(), q=tp.posterior(),
                            null=tp.null_probability())
                if (i % 3 == 0) or i > len(hists[name]) - 30:
                    rel = tp.reliability()
                    rows.update(rel=(rel.agreement, rel.word_error, rel.button_error, rel.words, rel.buttons),
                                mist=tp.mistake_probabilities())
                if i % 7 == 0:
                    rows.update(mp=tp.meaning_probabilities(), w=tp.em_weights(),
                                agree=tp.meaning_agreement(int(np.argmax(rows["q"]))))
                for k, v in rows.items():
                    out.setdefault(k, []).append(digest(v))
            for k, v in out.items():
                print(name, k, len(v), hashlib.sha256("".join(v).encode()).hexdigest()[:16])
