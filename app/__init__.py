"""The letitroll lab in the browser: a thin layer over core/ (see DESIGN.md)."""
