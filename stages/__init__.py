"""The pipeline stages: each a plain function from inputs to artifacts in a run folder."""
