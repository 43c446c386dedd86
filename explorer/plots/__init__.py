"""matplotlib plots: images for the GUI, figures for the command line."""
