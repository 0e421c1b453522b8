"""Every matplotlib picture of the package (Agg backend, files only)."""
