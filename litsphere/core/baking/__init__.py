"""The bake pipeline: backends and the policy choosing one, raster, fill, blur, soft seams, the incremental baker."""
