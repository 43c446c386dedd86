"""The rolling tyre on a road in the time domain: roads, forces, stepping."""
