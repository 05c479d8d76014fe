"""Axisymmetric thin-film (lubrication) check of the reduced model."""
