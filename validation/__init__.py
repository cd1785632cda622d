"""Validation of the toolkit against the reduced-order paper's results (REFERENCE.md section 6)."""
