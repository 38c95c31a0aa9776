"""Molecules, crystals and particle simulations: atoms as arrays, and how they become spheres."""

from .frames import AtomFrames, Atoms

__all__ = ["AtomFrames", "Atoms"]
