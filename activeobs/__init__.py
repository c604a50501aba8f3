"""activeobs: active observation for autonomous robots.

A robot decides, schedules and runs observation behaviors (search for what it does not know,
verify what may have gone stale) in the slack of its task deadlines.
"""

__version__ = "0.1.0"
