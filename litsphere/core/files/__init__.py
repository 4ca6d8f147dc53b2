"""Files in and out: images (PNG, 16-bit PNG, EXR), atomic writes, output names, our own cache files, Blender's folder."""
