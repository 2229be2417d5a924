"""Scenario files shipped with the package, one per named robot (see docs/scenario.md)."""
