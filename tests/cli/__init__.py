"""Regression tests of the command line as a process: run folders, signals, streams."""
