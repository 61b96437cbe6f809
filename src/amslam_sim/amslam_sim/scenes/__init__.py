"""Procedural rooms: layouts, furnishing, small objects, the splits and their seed spaces."""
