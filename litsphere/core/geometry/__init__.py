"""The capture maths: the sphere map, triangles and their 4-1 mapping, circles, MatCap import, analytic test art."""
