"""The compiled texel kernels: kernel.c, its checked boundary, loading the builds."""
