"""Real scans in: point-cloud formats, the scanner's pose (levelling), projection of a cloud
onto the range image, and the inputs of ``traversa predict``."""
