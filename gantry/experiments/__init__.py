"""The experiments: a run's options and presets, training, evaluation and its report,
sweeps and the plots that compare runs."""
