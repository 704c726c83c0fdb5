"""Discrepancy: test the base model against the data, name the missing mechanism, measure the gain."""

from .diagnose import ALPHA, SPURIOUS, CandidateFit, Diagnosis, diagnose, noise_test

__all__ = ["ALPHA", "SPURIOUS", "CandidateFit", "Diagnosis", "diagnose", "noise_test"]
