"""football_env package."""
