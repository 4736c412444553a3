"""Algorithm 1 for every equivalence class at once: the scores behind the task posterior.

:mod:`learner.posterior` keeps Algorithm 2's bookkeeping (steps, classes, the null
hypothesis) and asks an engine for one penalised log evidence per class (Eq. 2, 5, 6):

- :mod:`~learner.engines.gaussian`: EM (Eq. 3, 4) for the Gaussian instruction model, as a few
  matrix products over all classes, and the null hypothesis's one-Gaussian score;
- :mod:`~learner.engines.discriminative`: EM with scikit-learn's SVM or logistic regression on
  hard labels, one fit per distinct labelling.

Arrays are laid out (classes, meanings, signals); :func:`learner.em.fit_em` is the one-class
specification both must agree with.
"""
