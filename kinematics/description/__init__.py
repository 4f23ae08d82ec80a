"""Describing a mechanism: topology dataclasses, the builder, robot files and the library of standard robots."""
