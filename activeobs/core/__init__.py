"""Small shared building blocks: clocks and errors."""
