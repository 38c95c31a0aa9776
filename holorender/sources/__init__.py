"""What becomes spheres: objects and meshes spherized (:mod:`.objects`, :mod:`.geometry`,
:mod:`.mesh`, :mod:`.shading`), point clouds (:mod:`.pointcloud`), molecules, crystals and
simulations (:mod:`.atoms`), and materials given by group (:mod:`.material_groups`).
Each turns NumPy arrays into a :class:`~holorender.core.spheres.SphereSet`; the files they
come from are read in :mod:`holorender.formats`."""
