"""The project file: its schema, the model, reading, writing, the bake key."""
