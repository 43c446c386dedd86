"""The static state: inflation and the loaded tyre on the road (Newton)."""
