"""One module per ``testbed`` subcommand; each exposes ``register(subparsers)``."""
