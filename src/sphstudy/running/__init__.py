"""Running cases: one driver over fixed and moving problems, what every run attaches,
references, batches."""
