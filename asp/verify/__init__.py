"""Packaged verifier rule files."""
