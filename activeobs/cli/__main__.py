"""`python -m activeobs.cli` runs the same app as the `activeobs` console script."""

from activeobs.cli.main import main

main()
