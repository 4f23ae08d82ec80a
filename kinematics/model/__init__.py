"""The symbolic model of a mechanism: X, F(X) = 0, E_k and its M | N | K split (paper §2-4)."""
