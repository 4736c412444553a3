"""Reproductions of the paper's section III-B: Table I and Figures 4-9."""
