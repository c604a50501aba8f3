"""The domain model: facts, task behaviors (alpha) and observation behaviors (beta)."""
