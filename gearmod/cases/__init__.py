"""Built-in cases: TOML spec files, each with its source and assumptions written inside."""
