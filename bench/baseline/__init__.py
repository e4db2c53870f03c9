"""Code kept as it was, to time the current code beside it (make bench)."""
