"""Planners of the 000 expert methods: state that spans steps and turns into flags + a Plan."""
