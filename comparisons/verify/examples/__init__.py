"""Models the suite did not come from: an independent scipy implementation of the paper and a wrong model."""
