"""Planning parallel robots in shared scenes."""
