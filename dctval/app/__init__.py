"""The application layer: compare a log, run a campaign, a study or a diagnosis, infer a
scenario. Combines io, model, launch, spectral, validate and report; the CLI calls only this
layer (and the lower ones for printing)."""
