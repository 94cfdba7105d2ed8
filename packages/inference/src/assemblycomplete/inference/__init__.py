"""Object library, PCA scaling, registration and library matching."""
