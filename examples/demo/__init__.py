"""The bundled demo project that `litsphere edit` opens with no argument."""
