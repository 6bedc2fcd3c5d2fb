"""Tests of the sensitivity studies (seed 004 §6)."""
