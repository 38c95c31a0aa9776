"""What every stage shares: the :class:`~.spheres.SphereSet` (the one data type that flows
through the pipeline), the settings (:mod:`.config`: every option with its default, check
and help; scene files), sRGB (:mod:`.colors`), progress bars (:mod:`.progress`) and
atomic file writes (:mod:`.atomic`). It imports nothing of the stages above it."""
