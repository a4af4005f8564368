"""Figure helpers for the book notebooks (matplotlib; functions return Figures)."""
