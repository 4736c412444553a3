"""The task posterior (Algorithm 2): q over every task hypothesis, and the null.

For every hypothesis xi_k the learner labels the past steps with the meanings xi_k implies
(z, :mod:`learner.frames`), fits an instruction model to the signals under those labels
(Algorithm 1, by EM: :mod:`learner.engines`) and scores how well it explains them:

    L_k = prod_i sum_j p(n_i | j, theta_k) p(d_i | j) z_ij^k        (Eq. 2, 5 and 6)

One concept a file:

- :mod:`.task_posterior`: :class:`TaskPosterior`, the API (add a step; ask q, the null's mass,
  the meanings); a query never changes it.
- :mod:`.classes`: the steps and the equivalence classes (II-C): hypotheses whose codes agree on
  every step so far share one model; classes only split.
- :mod:`.batch`: the plug-in EM score (the paper's, the default): theta_k fitted on all steps,
  which then score it.
- :mod:`.refresh`: focused EM, the refresh schedule that keeps a long session's step cheap.
- :mod:`.prequential`: each signal scored by the model fitted on the signals before it.
- :mod:`.statistics`: the running one-step statistics the prequential and one-step scores use.
- :mod:`.null`: "the signals mean nothing" ("I can't tell yet"), its BIC penalty and the mix.
- :mod:`.reliability`: the teacher's error rates under Beta priors: reported (how often the
  answers agree, which were mistakes), and integrated out of the score with ``learn_reliability``.
- :mod:`.options`: the options, checked once.

:class:`learner.reference.ReferencePosterior` is the plain loop over hypotheses that this
must agree with.
"""

from parlance.learner.posterior.null import extra_parameters, null_penalty
from parlance.learner.posterior.refresh import FOCUS_FROM, FOCUS_NATS, refresh_point
from parlance.learner.posterior.options import EM_OPTIONS, SCORES
from parlance.learner.posterior.task_posterior import TaskPosterior

__all__ = ["TaskPosterior", "SCORES", "EM_OPTIONS", "FOCUS_NATS", "FOCUS_FROM", "refresh_point",
           "null_penalty", "extra_parameters"]
