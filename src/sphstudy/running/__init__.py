"""Running cases: one case to its file content (fixed and moving), what every run attaches, references, batches."""
