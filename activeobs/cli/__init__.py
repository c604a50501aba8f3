"""The `activeobs` command line (typer). Commands live in one module per topic."""
