"""Commands, view providers and task panels.  Nothing here computes geometry."""
