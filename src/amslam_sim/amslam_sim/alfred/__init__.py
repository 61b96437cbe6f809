"""The ALFRED replica: ALFRED's data, floor plans fitted from it, its tasks, expert replay and
conversion."""
