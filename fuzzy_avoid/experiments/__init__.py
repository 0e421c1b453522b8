"""The paper's experiments (`fuzzy-avoid experiment NAME`), one module each; see common.py."""
