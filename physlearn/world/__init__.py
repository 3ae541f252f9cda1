"""The pucks microworld: geometry, world setups, start states, the cursor and the batched simulator."""
