"""Built-in hands plugins."""
