"""Interactive widgets for the book notebooks (ipywidgets; testable without a browser)."""
