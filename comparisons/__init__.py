"""Comparisons of the reduced and thin-film models, and the multiring command line."""
