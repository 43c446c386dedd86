"""tyre-modal explorer: the command line, the viser web GUI and rerun recordings.

GUI and recording libraries (viser, trimesh, rerun) are imported lazily, inside the functions that
need them, so that ``import tyremodal.explorer`` and the non-GUI commands stay light.
"""
