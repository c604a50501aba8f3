"""The six agents of the paper's architecture (section 4.1), one module each."""
