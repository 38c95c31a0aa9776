"""The renderer, split the way light flows: camera, shapes, materials, lights, integrator, film.

:mod:`.passes` is the entry point (``render(spheres, settings)``, the :class:`Renderer` that
builds a scene once and renders it in passes); :mod:`.scene` puts the Mitsuba scene together
from :mod:`.camera`, :mod:`.shapes`, :mod:`.materials`, :mod:`.lights`, :mod:`.texture` and
:mod:`.integrator`; :mod:`.film` writes the images. :mod:`.variant` picks the Mitsuba variant
and loads holorender's plugins for it. Importing this package loads nothing of Mitsuba:
``holorender.renderer.film`` reads and writes images without it.
"""
