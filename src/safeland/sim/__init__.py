"""The built-in simulator: pure functions over batched NumPy arrays (no gymnasium, no torch)."""
