"""`python -m fuzzy_avoid` is the `fuzzy-avoid` command."""

from fuzzy_avoid.cli.app import main

raise SystemExit(main())
