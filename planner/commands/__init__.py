"""Subcommands of the parakin command line."""
