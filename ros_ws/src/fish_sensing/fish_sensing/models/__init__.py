"""Shipped trained weights and their manifests (package data, installed with the package)."""
