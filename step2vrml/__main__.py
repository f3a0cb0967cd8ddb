"""`python -m step2vrml` runs the command line."""

from .cli import main

raise SystemExit(main())
