"""Built-in closure plugins."""
