"""The interactive editor (`litsphere edit`): imgui-bundle windows over the core and renderer."""
