"""The explorer's viser web GUI: app, state, engine, scene and panels."""
