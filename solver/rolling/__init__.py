"""The rolling tyre in the axle-fixed frame: rotating model and responses."""
