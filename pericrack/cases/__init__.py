"""The Kalthoff-Winkler cases of the paper (examples/kalthoff-winkler/kw.in)."""
