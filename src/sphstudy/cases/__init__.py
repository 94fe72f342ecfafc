"""A case: its fields and checks, its name and options, its cost."""
