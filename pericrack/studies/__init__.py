"""The studies: micro-cracks, accuracy, stability, precision, their statistics and builds."""
