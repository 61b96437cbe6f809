"""The procedural benchmark's tasks: sampling ALFRED-style tasks in procedural rooms, and
their provider."""
