"""What a lit sphere splits into and how it turns: lighting/detail, diffuse/specular, the moving light."""
