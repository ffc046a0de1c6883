"""Typed, versioned documents the toolkit writes and reads (pydantic models with ``schema_version``)."""
