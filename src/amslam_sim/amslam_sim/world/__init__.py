"""The world model: geometry, scenes and objects, the catalogue, shapes, the navigation grid,
the agent."""
