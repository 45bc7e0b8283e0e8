"""The core every other layer builds on: errors, the central ``Recording``, channels and units,
TOML reading, progress and the resolver of bundled resources. Imports nothing else of dctval."""
