"""Storage: the labelled episode datasets and the rerun recordings, written atomically."""
