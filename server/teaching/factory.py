"""How the app builds a session's learner: its configuration of `learner.agent.Learner`, and a
reused instruction model from its stored form. One place, so the service, the learners' cache,
the worker processes and the warm-up build the same learner."""

from __future__ import annotations

from parlance.server.teaching.views import inputs


def make_learner(frame: str, modality: str, reused, action_selection: str = "egreedy"):
    """A session's empty learner (the app's configuration of `learner.agent.Learner`)."""
    from parlance.learner.agent import Learner, LearnerConfig

    uses_words, uses_buttons = inputs(modality)
    config = LearnerConfig(frame=frame, use_words=uses_words, use_buttons=uses_buttons,
                           action_selection=action_selection)
    return Learner(config, reused=reused)


def reused_from_dict(d: dict):
    from parlance.learner.reuse import ReusedModel

    return ReusedModel.from_dict(d)
