"""Mesh files in: OBJ, STL, OFF, PLY and glTF, read with bounds."""
