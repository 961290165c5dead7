"""`python -m hrl_from_scratch` runs the command line."""

from hrl_from_scratch.cli import main

raise SystemExit(main())
