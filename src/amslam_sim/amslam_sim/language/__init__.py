"""Language of the procedural tasks: instructions, goal texts, the lexicon, spatial hints."""
