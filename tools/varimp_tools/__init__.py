"""varimp tools: protocol, bus load, teaching, experiments. Run each module with --help."""
