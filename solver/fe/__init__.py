"""The finite-element model of a preset: mesh, shapes, assembly, materials, loads."""
