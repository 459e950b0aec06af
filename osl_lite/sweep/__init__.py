"""Sweeps: a grid of scenarios x methods x overrides, each cell a trials run (osl-lite sweep)."""
