"""Table-tennis humanoid arm on Drake, driven by style-adaptive DMPs."""
