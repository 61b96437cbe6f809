"""Seeing the world: the ray-box caster, draw lists, the top-down picture, the ground-truth
semantic map."""
