"""The shipped configuration files (robots/, scenarios/, skills/), installed as package data so
that `importlib.resources` finds them in a wheel install as in the repository."""
