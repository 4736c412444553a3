"""Tests of the studies that live beside their results in docs/ (each made one figure)."""
