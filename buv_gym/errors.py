"""Exceptions shared by the command-line tools."""

from __future__ import annotations


class UserError(Exception):
    """A problem with what the user asked for; the CLI reports it in one line, exit status 2."""
