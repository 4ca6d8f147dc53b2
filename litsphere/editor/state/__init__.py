"""The editor's state and its verbs: project, selection, undo, files, captures."""
