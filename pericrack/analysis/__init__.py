"""The readers of the decks' files, crack metrics and speed, the metrics of a result, energy."""
