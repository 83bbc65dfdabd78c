"""Subcommands that live with later layers (flight-stack export, RL); registered if importable."""


def add_extra_commands(sub):
    return None
