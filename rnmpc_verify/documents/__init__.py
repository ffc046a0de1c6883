"""Typed, versioned documents (pydantic models with a ``schema_version``) that the toolkit writes and reads."""
