"""Typed, versioned documents (pydantic models with a ``schema_version``) the toolkit writes and reads."""
