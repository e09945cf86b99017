"""Evolution, runs and the command line of the ARE toolkit."""
