"""Tests of the measurement scripts in scripts/ that are not part of one package's area."""
