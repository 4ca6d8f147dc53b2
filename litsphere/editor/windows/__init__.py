"""The editor's docked windows: each draws, reads the state and asks its verbs."""
