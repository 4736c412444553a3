"""The learner: the paper's Algorithms 1 and 2 over the 624 pick-and-place task hypotheses.

Functional core: numpy in, numpy out. No files, sockets, clocks or globals; randomness only
from a `numpy.random.Generator` passed in. `learner.cli` and `learner.experiments` are the
only modules that touch files.
"""
