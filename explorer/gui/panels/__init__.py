"""The result panels of the explorer's web GUI."""
