"""Analysis of a model at assembled configurations: assembly, mobility, elimination, singularity measures."""
