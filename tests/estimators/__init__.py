"""Tests of the estimators package."""
